//! The ray tree drawn over two orthographic projections of the scene, for slides and notes.
//!
//! The left panel looks at the scene from the side (depth along the camera's view to the right,
//! the camera's up upwards), the right one from above (the camera's right to the right, depth
//! upwards). Both show the camera, the outlines of the objects (spheres as circles, bounded
//! shapes, meshes and instances as their bounding boxes, planes as a line when seen edge-on) and
//! the rays coloured by kind. Rays that leave the scene are drawn a fixed length; shadow rays end
//! at the light sample (or at the view's edge).

use std::fmt::Write;

use super::observer::TracedKind;
use super::tree::{Outcome, RayNode};
use super::SampleTree;
use crate::accel::Aabb;
use crate::geometry::Shape;
use crate::math::{Vec2, Vec3};
use crate::scene::{Geometry, ObjectKind, Scene};

/// Colours of the ray kinds (and the legend).
const COLOURS: [(&str, &str); 7] = [
    ("camera", "#222222"),
    ("reflection", "#1f5fd0"),
    ("refraction", "#18a050"),
    ("glossy", "#9b30c8"),
    ("shadow (lit)", "#f0a000"),
    ("shadow (blocked)", "#d02020"),
    ("escaped", "#888888"),
];

fn colour(name: &str) -> &'static str {
    COLOURS
        .iter()
        .find(|(n, _)| *n == name)
        .map_or("#000000", |(_, c)| c)
}

/// What to draw of each tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Detail {
    /// Every ray, shadow rays included (one pixel).
    Full,
    /// The camera ray and the rays leaving its first hit, no shadow rays (many pixels).
    FirstBounce,
}

/// A segment to draw, in world space.
struct Segment {
    from: Vec3,
    to: Vec3,
    colour: &'static str,
    dashed: bool,
}

/// The camera's frame: where it is and its right, up and forward directions.
struct View {
    eye: Vec3,
    right: Vec3,
    up: Vec3,
    forward: Vec3,
}

impl View {
    fn of(scene: &Scene) -> View {
        let camera = scene.camera();
        let at = |x: f32, y: f32| camera.generate_ray(Vec2::new(x, y), Vec2::ZERO, 0.0);
        let centre = at(0.5, 0.5);
        let forward = centre.direction.normalize_or_zero();
        // the film's axes, from rays through its edges (works for pinhole and orthographic)
        let edge = |a: (f32, f32), b: (f32, f32)| {
            let (ra, rb) = (at(a.0, a.1), at(b.0, b.1));
            let d = (rb.direction - ra.direction) + (rb.origin - ra.origin);
            (d - forward * d.dot(forward)).normalize_or_zero()
        };
        let right = edge((0.0, 0.5), (1.0, 0.5));
        let mut up = edge((0.5, 1.0), (0.5, 0.0));
        if up == Vec3::ZERO {
            up = right.cross(forward).normalize_or_zero();
        }
        View {
            eye: centre.origin,
            right,
            up,
            forward,
        }
    }

    /// Panel coordinates (x right, y up) of a point in panel `side` (true: side view).
    fn project(&self, p: Vec3, side: bool) -> Vec2 {
        let d = p - self.eye;
        if side {
            Vec2::new(d.dot(self.forward), d.dot(self.up))
        } else {
            Vec2::new(d.dot(self.right), d.dot(self.forward))
        }
    }

    /// The direction the panel looks along.
    fn normal(&self, side: bool) -> Vec3 {
        if side {
            self.right
        } else {
            self.up
        }
    }
}

/// Draws `trees` over the scene as a standalone SVG document.
pub fn draw(scene: &Scene, trees: &[SampleTree], detail: Detail) -> String {
    let view = View::of(scene);
    // the extent: the camera, every ray origin and hit point; escaped rays then get a length
    let mut span = 1.0f32;
    for tree in trees {
        for node in tree.root.walk() {
            span = span.max((node.origin - view.eye).length());
            if let Outcome::Surface(s) = &node.outcome {
                span = span.max((s.point - view.eye).length());
            }
        }
    }
    let mut segments = Vec::new();
    for tree in trees {
        collect(&tree.root, detail, &mut segments, Some(span * 0.35));
    }
    let mut points: Vec<Vec3> = vec![view.eye];
    for s in &segments {
        points.push(s.from);
        points.push(s.to);
    }
    let size = 420.0f32;
    let margin = 24.0f32;
    let mut svg = String::new();
    let title = match trees {
        [one] => format!(
            "glint explain: pixel {},{} sample {}",
            one.x, one.y, one.sample
        ),
        _ => format!(
            "glint explain: {} pixel samples, first bounces",
            trees.len()
        ),
    };
    let _ = write!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"sans-serif\" font-size=\"11\">\n<title>{title}</title>\n\
         <rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n",
        w = 2.0 * size + 3.0 * margin,
        h = size + 2.0 * margin + 40.0
    );
    for (panel, side) in [(0, true), (1, false)] {
        let ox = margin + panel as f32 * (size + margin);
        let oy = margin;
        // fit the panel to the points' projections
        let projected: Vec<Vec2> = points.iter().map(|p| view.project(*p, side)).collect();
        let (mut lo, mut hi) = (projected[0], projected[0]);
        for p in &projected {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let pad = (hi - lo).max_element().max(1e-3) * 0.15;
        lo -= Vec2::splat(pad);
        hi += Vec2::splat(pad);
        let scale = size / (hi - lo).max_element();
        let centre = (lo + hi) * 0.5;
        let to_svg = |p: Vec2| {
            let q = (p - centre) * scale;
            (ox + size * 0.5 + q.x, oy + size * 0.5 - q.y)
        };
        let _ = writeln!(
            svg,
            "<g><rect x=\"{ox}\" y=\"{oy}\" width=\"{size}\" height=\"{size}\" fill=\"#fafafa\" stroke=\"#cccccc\"/>\n\
             <text x=\"{}\" y=\"{}\">{}</text>",
            ox + 4.0,
            oy + size + 14.0,
            if side {
                "side view (depth →, up ↑)"
            } else {
                "top view (right →, depth ↑)"
            }
        );
        let _ = writeln!(
            svg,
            "<clipPath id=\"clip{panel}\"><rect x=\"{ox}\" y=\"{oy}\" width=\"{size}\" height=\"{size}\"/></clipPath>\n<g clip-path=\"url(#clip{panel})\">"
        );
        outlines(&mut svg, scene, &view, side, &to_svg, scale);
        for s in &segments {
            let (a, b) = (
                to_svg(view.project(s.from, side)),
                to_svg(view.project(s.to, side)),
            );
            let _ = writeln!(
                svg,
                "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{}\" stroke-width=\"1.2\"{}/>",
                a.0,
                a.1,
                b.0,
                b.1,
                s.colour,
                if s.dashed {
                    " stroke-dasharray=\"4 3\""
                } else {
                    ""
                }
            );
        }
        // the camera
        let (cx, cy) = to_svg(view.project(view.eye, side));
        let _ = writeln!(
            svg,
            "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"4\" fill=\"#222222\"/><text x=\"{:.1}\" y=\"{:.1}\">camera</text>",
            cx + 6.0,
            cy - 6.0
        );
        svg.push_str("</g></g>\n");
    }
    // the legend
    let y = size + 2.0 * margin + 22.0;
    let mut x = margin;
    for (name, c) in COLOURS {
        let _ = writeln!(
            svg,
            "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{c}\" stroke-width=\"2\"{}/><text x=\"{}\" y=\"{}\">{name}</text>",
            x + 18.0,
            if name == "shadow (blocked)" { " stroke-dasharray=\"4 3\"" } else { "" },
            x + 22.0,
            y + 4.0
        );
        x += 30.0 + 7.0 * name.len() as f32;
    }
    svg.push_str("</svg>\n");
    svg
}

/// Collects the segments of a ray and its children. Escaped rays get a finite end from `escape`.
fn collect(node: &RayNode, detail: Detail, out: &mut Vec<Segment>, escape: Option<f32>) {
    let kind = match node.kind {
        TracedKind::Camera => "camera",
        TracedKind::Reflection => "reflection",
        TracedKind::Refraction => "refraction",
        TracedKind::Glossy => "glossy",
    };
    match &node.outcome {
        Outcome::Miss(_) => {
            let length = escape.unwrap_or(1.0);
            out.push(Segment {
                from: node.origin,
                to: node.origin + node.direction * length,
                colour: colour("escaped"),
                dashed: false,
            });
            let _ = kind;
        }
        Outcome::Surface(s) => {
            out.push(Segment {
                from: node.origin,
                to: s.point,
                colour: colour(kind),
                dashed: false,
            });
            if detail == Detail::Full {
                for group in s.direct.iter().flat_map(|d| &d.sources) {
                    for sample in &group.samples {
                        let Some(shadow) = sample.record.shadow else {
                            continue;
                        };
                        let length = if shadow.limit.is_finite() {
                            shadow.limit
                        } else {
                            escape.unwrap_or(1.0)
                        };
                        out.push(Segment {
                            from: shadow.ray.origin,
                            to: shadow.ray.origin + shadow.ray.direction * length,
                            colour: colour(if shadow.blocked {
                                "shadow (blocked)"
                            } else {
                                "shadow (lit)"
                            }),
                            dashed: shadow.blocked,
                        });
                    }
                }
            }
            if detail == Detail::Full || node.depth == 0 {
                for lobe in &s.lobes {
                    for ray in &lobe.rays {
                        let child = if detail == Detail::Full {
                            Detail::Full
                        } else {
                            Detail::FirstBounce
                        };
                        if detail == Detail::FirstBounce {
                            // only the ray itself, to its hit or a fixed length
                            let end = match &ray.outcome {
                                Outcome::Surface(h) => h.point,
                                Outcome::Miss(_) => {
                                    ray.origin + ray.direction * escape.unwrap_or(1.0)
                                }
                            };
                            out.push(Segment {
                                from: ray.origin,
                                to: end,
                                colour: colour(match ray.kind {
                                    TracedKind::Reflection => "reflection",
                                    TracedKind::Refraction => "refraction",
                                    _ => "glossy",
                                }),
                                dashed: false,
                            });
                        } else {
                            collect(ray, child, out, escape);
                        }
                    }
                }
            }
        }
    }
}

/// The outlines of the scene's top-level objects in one panel.
fn outlines(
    svg: &mut String,
    scene: &Scene,
    view: &View,
    side: bool,
    to_svg: &dyn Fn(Vec2) -> (f32, f32),
    scale: f32,
) {
    let stroke = "fill=\"none\" stroke=\"#777777\" stroke-width=\"1\"";
    for object in scene.objects() {
        let bounds = match &object.kind {
            ObjectKind::Shape(Shape::Sphere(s)) => {
                let (cx, cy) = to_svg(view.project(s.center, side));
                let _ = writeln!(
                    svg,
                    "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" {stroke}/>",
                    s.radius * scale
                );
                continue;
            }
            ObjectKind::Shape(Shape::Plane(p)) => {
                // only an edge-on plane has an outline: a line across the panel
                if p.normal.dot(view.normal(side)).abs() > 0.99 {
                    continue;
                }
                let n = Vec2::new(
                    p.normal.dot(if side { view.forward } else { view.right }),
                    p.normal.dot(if side { view.up } else { view.forward }),
                );
                if n.length() < 0.9 {
                    continue;
                }
                let along = Vec2::new(-n.y, n.x) * 1.0e4;
                let c = view.project(p.point, side);
                let (a, b) = (to_svg(c - along), to_svg(c + along));
                let _ = writeln!(
                    svg,
                    "<line x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" {stroke}/>",
                    a.0, a.1, b.0, b.1
                );
                continue;
            }
            ObjectKind::Shape(shape) => shape.bounds(),
            ObjectKind::Mesh(g) => geometry_bounds(scene, g.0 as usize),
            ObjectKind::Instance {
                geometry,
                transform,
            } => geometry_bounds(scene, geometry.0 as usize).map(|b| transform.bounds_to_world(&b)),
        };
        if let Some(b) = bounds {
            box_outline(svg, &b, view, side, to_svg, stroke);
        }
    }
}

fn geometry_bounds(scene: &Scene, index: usize) -> Option<Aabb> {
    match scene.geometries().get(index)? {
        Geometry::Shape(shape, _) => shape.bounds(),
        Geometry::Mesh(mesh, _) => Some(mesh.accel.bounds()),
        Geometry::Group(_) => None,
    }
}

/// The twelve edges of a box, projected.
fn box_outline(
    svg: &mut String,
    b: &Aabb,
    view: &View,
    side: bool,
    to_svg: &dyn Fn(Vec2) -> (f32, f32),
    stroke: &str,
) {
    let corner = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { b.min.x } else { b.max.x },
            if i & 2 == 0 { b.min.y } else { b.max.y },
            if i & 4 == 0 { b.min.z } else { b.max.z },
        )
    };
    let mut path = String::new();
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                let (a, c) = (
                    to_svg(view.project(corner(i), side)),
                    to_svg(view.project(corner(i | bit), side)),
                );
                let _ = write!(path, "M{:.1} {:.1}L{:.1} {:.1}", a.0, a.1, c.0, c.1);
            }
        }
    }
    let _ = writeln!(svg, "<path d=\"{path}\" {stroke}/>");
}
