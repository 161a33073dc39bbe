//! The ray tree as indented text, one line per ray, hit, term and light sample.
//!
//! Numbers are rounded to four decimals for reading; `--json` gives them exactly.

use std::fmt::Write;

use super::observer::{Fresnel, TracedKind};
use super::tree::{LightGroup, Lobe, LobeRole, Outcome, RayNode};
use super::SampleTree;
use crate::math::{Vec2, Vec3};

fn v3(v: Vec3) -> String {
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}

fn v2(v: Vec2) -> String {
    format!("({:.4}, {:.4})", v.x, v.y)
}

/// The name of a ray's kind as the text and JSON print it.
pub fn kind_name(node: &RayNode) -> &'static str {
    match node.kind {
        TracedKind::Camera => "camera",
        TracedKind::Reflection => "reflection",
        TracedKind::Refraction => "refraction",
        TracedKind::Glossy => match node.lobe {
            Some(super::observer::GlossyLobe::Refraction) => "glossy refraction",
            _ => "glossy reflection",
        },
    }
}

/// The name of a lobe's term.
pub fn role_name(role: LobeRole) -> &'static str {
    match role {
        LobeRole::Mirror => "mirror km",
        LobeRole::TotalInternalReflection => "transmission kt, total internal reflection",
        LobeRole::FresnelReflection => "transmission kt, reflected part R",
        LobeRole::FresnelRefraction => "transmission kt, refracted part 1-R",
        LobeRole::ChosenReflection => "transmission kt, reflection chosen (u < R)",
        LobeRole::ChosenRefraction => "transmission kt, refraction chosen (u >= R)",
    }
}

/// Several samples' trees, one after the other.
pub fn render_all(trees: &[SampleTree]) -> String {
    let mut out = String::new();
    for (i, tree) in trees.iter().enumerate() {
        if i > 0 {
            out.push('\n');
        }
        out.push_str(&render(tree));
    }
    out
}

/// One sample's tree.
pub fn render(tree: &SampleTree) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "pixel {},{} sample {}: film {} (filter offset {}, weight {}), lens {}, time {:.4}",
        tree.x,
        tree.y,
        tree.sample,
        v2(tree.film),
        v2(tree.filter_offset),
        tree.filter_weight,
        v2(tree.lens),
        tree.time
    );
    let _ = writeln!(
        out,
        "sample radiance {} (the film adds it times the filter weight); tree total {}",
        v3(tree.radiance),
        if tree.total().to_array().map(f32::to_bits) == tree.radiance.to_array().map(f32::to_bits) {
            "matches bit for bit"
        } else {
            "DIFFERS"
        }
    );
    let c = &tree.counters;
    let _ = writeln!(
        out,
        "rays: {} camera, {} shadow, {} reflection, {} refraction",
        c.camera, c.shadow, c.reflection, c.refraction
    );
    ray(&mut out, &tree.root, 0);
    out
}

fn ray(out: &mut String, node: &RayNode, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        out,
        "{pad}{} ray, depth {}: origin {} direction {}",
        kind_name(node),
        node.depth,
        v3(node.origin),
        v3(node.direction)
    );
    let pad = "  ".repeat(indent + 1);
    match &node.outcome {
        Outcome::Miss(radiance) => {
            let _ = writeln!(out, "{pad}missed: background/environment {}", v3(*radiance));
        }
        Outcome::Surface(s) => {
            let _ = writeln!(
                out,
                "{pad}hit {}, material \"{}\", t {:.4}, {} side, point {}",
                s.object_name,
                s.material,
                s.t,
                if s.entering { "front" } else { "back" },
                v3(s.point)
            );
            let _ = writeln!(
                out,
                "{pad}normals: geometric {} shading {}, uv {}",
                v3(s.geometric_normal),
                v3(s.shading_normal),
                v2(s.uv)
            );
            if let Some(emitted) = s.emitter {
                let _ = writeln!(out, "{pad}area light surface: returns {}", v3(emitted));
            } else {
                let (ka, a, value) = s.ambient;
                let _ = writeln!(
                    out,
                    "{pad}ambient ka {} x A {} = {}",
                    v3(ka),
                    v3(a),
                    v3(value)
                );
                if let Some(ke) = s.emission {
                    let _ = writeln!(out, "{pad}emission ke {}", v3(ke));
                }
                if let Some(direct) = &s.direct {
                    let _ = writeln!(
                        out,
                        "{pad}direct light: kd {} ks {} shininess {}",
                        v3(direct.kd),
                        v3(direct.ks),
                        direct.shininess
                    );
                    for group in &direct.sources {
                        light_group(out, group, node, indent + 2);
                    }
                }
                if s.depth_limited {
                    let _ = writeln!(out, "{pad}at max_depth: no secondary rays");
                }
                if let Some((kt, fresnel)) = s.transmission {
                    let split = match fresnel {
                        Fresnel::TotalInternalReflection => "total internal reflection".into(),
                        Fresnel::Split { r } => format!("Fresnel R {r:.4}, both branches"),
                        Fresnel::Choice { r, u } => {
                            format!("Fresnel R {r:.4}, one branch chosen by u {u:.4}")
                        }
                    };
                    let _ = writeln!(out, "{pad}transmission kt {}: {split}", v3(kt));
                }
                for l in &s.lobes {
                    lobe(out, l, s.mirror, indent + 1);
                }
            }
            let _ = writeln!(
                out,
                "{pad}own terms {} x weight {} = {} of the pixel sample",
                v3(node.local()),
                v3(node.throughput),
                v3(node.contribution())
            );
        }
    }
    let _ = writeln!(out, "{pad}= radiance {}", v3(node.radiance));
}

fn light_group(out: &mut String, group: &LightGroup, node: &RayNode, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        out,
        "{pad}{}: {} sample(s), mean {}",
        group.name,
        group.count,
        v3(group.evaluate())
    );
    for (i, sample) in group.samples.iter().enumerate() {
        let r = &sample.record;
        let shadow = match (&r.shadow, &sample.blocker) {
            (None, _) => "below the horizon, no shadow ray".to_string(),
            (Some(s), _) if !s.blocked => "shadow ray unblocked".to_string(),
            (Some(_), Some(name)) => format!("shadow ray blocked by {name}"),
            (Some(_), None) => "shadow ray blocked".to_string(),
        };
        let value = r.value.unwrap_or_default();
        let _ = writeln!(
            out,
            "{pad}  sample {i}: wi {} E {}{} n.l {:.4}; {shadow}; diffuse {} specular {} -> {} (pixel share {})",
            v3(r.wi),
            v3(r.radiance),
            if r.pdf != 1.0 { format!(" / pdf {:.4}", r.pdf) } else { String::new() },
            r.cosine,
            v3(r.diffuse),
            v3(r.specular),
            v3(value),
            v3(node.throughput * value / group.count as f32)
        );
    }
}

fn lobe(out: &mut String, l: &Lobe, _km: Option<Vec3>, indent: usize) {
    let pad = "  ".repeat(indent);
    let _ = writeln!(
        out,
        "{pad}{}: {} {} ray(s){}",
        role_name(l.role),
        l.count,
        if l.glossy { "glossy" } else { "ideal" },
        if l.glossy { ", averaged" } else { "" }
    );
    for r in &l.rays {
        ray(out, r, indent + 1);
    }
}
