//! The ray tree as JSON (schema in docs/explain.md, `"version": 1`).
//!
//! Numbers are f32 values printed exactly (shortest round-trip form), so a reader can redo the
//! sums bit for bit; infinite distances and limits are `null`.

use serde_json::{json, Value};

use super::observer::{Fresnel, LightSource};
use super::text::kind_name;
use super::tree::{LightGroup, Lobe, Outcome, RayNode};
use super::SampleTree;
use crate::math::{Vec2, Vec3};

/// The version of the JSON layout.
pub const VERSION: u32 = 1;

fn v3(v: Vec3) -> Value {
    json!([v.x, v.y, v.z])
}

fn v2(v: Vec2) -> Value {
    json!([v.x, v.y])
}

/// Several samples' trees as one document: `{"version": 1, "samples": [...]}`.
pub fn document(trees: &[SampleTree]) -> Value {
    json!({
        "version": VERSION,
        "samples": trees.iter().map(sample).collect::<Vec<_>>(),
    })
}

/// One sample's tree.
pub fn sample(tree: &SampleTree) -> Value {
    let total = tree.total();
    let c = &tree.counters;
    json!({
        "pixel": [tree.x, tree.y],
        "sample": tree.sample,
        "film": v2(tree.film),
        "filter_offset": v2(tree.filter_offset),
        "filter_weight": tree.filter_weight,
        "lens": v2(tree.lens),
        "time": tree.time,
        "radiance": v3(tree.radiance),
        "total": v3(total),
        "exact": total.to_array().map(f32::to_bits) == tree.radiance.to_array().map(f32::to_bits),
        "rays": {
            "camera": c.camera,
            "shadow": c.shadow,
            "reflection": c.reflection,
            "refraction": c.refraction,
        },
        "tree": ray(&tree.root),
    })
}

fn ray(node: &RayNode) -> Value {
    let mut out = json!({
        "kind": match node.kind {
            super::observer::TracedKind::Glossy => "glossy",
            _ => kind_name(node),
        },
        "lobe": node.lobe,
        "depth": node.depth,
        "origin": v3(node.origin),
        "direction": v3(node.direction),
        "time": node.time,
        "radiance": v3(node.radiance),
        "weight": v3(node.throughput),
        "contribution": v3(node.contribution()),
    });
    match &node.outcome {
        Outcome::Miss(radiance) => out["miss"] = v3(*radiance),
        Outcome::Surface(s) => {
            let direct = s.direct.as_ref().map(|d| {
                json!({
                    "kd": v3(d.kd),
                    "ks": v3(d.ks),
                    "shininess": d.shininess,
                    "lights": d.sources.iter().map(|g| light_group(g, node)).collect::<Vec<_>>(),
                })
            });
            let transmission = s.transmission.map(|(kt, fresnel)| {
                let fresnel = match fresnel {
                    Fresnel::TotalInternalReflection => {
                        json!({"mode": "total_internal_reflection"})
                    }
                    Fresnel::Split { r } => json!({"mode": "split", "r": r}),
                    Fresnel::Choice { r, u } => json!({"mode": "choice", "r": r, "u": u}),
                };
                json!({"kt": v3(kt), "fresnel": fresnel})
            });
            out["hit"] = json!({
                "object": s.object,
                "object_name": s.object_name,
                "material": s.material,
                "t": s.t,
                "point": v3(s.point),
                "geometric_normal": v3(s.geometric_normal),
                "shading_normal": v3(s.shading_normal),
                "uv": v2(s.uv),
                "front": s.entering,
                "emitter": s.emitter.map(v3),
                "ambient": {"ka": v3(s.ambient.0), "A": v3(s.ambient.1), "value": v3(s.ambient.2)},
                "emission": s.emission.map(v3),
                "direct": direct,
                "depth_limited": s.depth_limited,
                "mirror": s.mirror.map(|km| json!({"km": v3(km)})),
                "transmission": transmission,
                "lobes": s.lobes.iter().map(lobe).collect::<Vec<_>>(),
            });
        }
    }
    out
}

fn light_group(group: &LightGroup, node: &RayNode) -> Value {
    let source = match group.source {
        LightSource::Light(index) => json!({"type": "light", "index": index}),
        LightSource::Emitter(material) => json!({"type": "emitter", "material": material.0}),
        LightSource::Environment => json!({"type": "environment"}),
    };
    let samples: Vec<Value> = group
        .samples
        .iter()
        .map(|s| {
            let r = &s.record;
            json!({
                "wi": v3(r.wi),
                "distance": r.distance,
                "E": v3(r.radiance),
                "pdf": r.pdf,
                "cosine": r.cosine,
                "shadow": r.shadow.map(|sh| json!({
                    "origin": v3(sh.ray.origin),
                    "direction": v3(sh.ray.direction),
                    "limit": sh.limit,
                    "blocked": sh.blocked,
                    "blocker": s.blocker,
                })),
                "diffuse": v3(r.diffuse),
                "specular": v3(r.specular),
                "value": r.value.map(v3),
                "contribution": v3(node.throughput * r.value.unwrap_or_default() / group.count as f32),
            })
        })
        .collect();
    json!({
        "name": group.name,
        "source": source,
        "count": group.count,
        "mean": v3(group.evaluate()),
        "samples": samples,
    })
}

fn lobe(l: &Lobe) -> Value {
    json!({
        "role": l.role,
        "glossy": l.glossy,
        "count": l.count,
        "value": v3(l.evaluate()),
        "rays": l.rays.iter().map(ray).collect::<Vec<_>>(),
    })
}
