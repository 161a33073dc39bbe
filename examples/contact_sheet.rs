//! Renders a contact sheet of `examples/animation.toml` for the gallery: 12 of its 49 frames
//! (every fourth), tiled 4 × 3 in reading order, to `docs/gallery/animation.png`.
//!
//! ```text
//! cargo run --release --example contact_sheet [-- OUT.png]
//! ```
//!
//! Each tile is exactly the frame `glint render examples/animation.toml --frame N --width 144
//! --height 96` writes (the same library path), only tiled.

use std::path::{Path, PathBuf};

use glint::color::Color;
use glint::scene_file::parse_scene_builder_at;
use glint::{render, write_image, RenderOptions};

const COLUMNS: u32 = 4;
const ROWS: u32 = 3;
const TILE: (u32, u32) = (144, 96);
const GAP: u32 = 2;
const STEP: u32 = 4;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene_path = root.join("examples/animation.toml");
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("docs/gallery/animation.png"));
    let source = std::fs::read_to_string(&scene_path)?;
    let (w, h) = TILE;
    let sheet_w = COLUMNS * w + (COLUMNS + 1) * GAP;
    let sheet_h = ROWS * h + (ROWS + 1) * GAP;
    let mut sheet = vec![Color::splat(1.0); (sheet_w * sheet_h) as usize];
    for k in 0..COLUMNS * ROWS {
        let frame = k * STEP;
        let mut draft = parse_scene_builder_at(&source, &scene_path, Some(frame))?;
        draft.settings.width = w;
        draft.settings.height = h;
        let scene = draft.build()?;
        let pixels = render(&scene, &RenderOptions::default(), None)?
            .state
            .film
            .to_rgb();
        let (x0, y0) = (
            GAP + (k % COLUMNS) * (w + GAP),
            GAP + (k / COLUMNS) * (h + GAP),
        );
        for y in 0..h {
            for x in 0..w {
                sheet[((y0 + y) * sheet_w + x0 + x) as usize] = pixels[(y * w + x) as usize];
            }
        }
        eprintln!("frame {frame} done");
    }
    write_image(&out, sheet_w, sheet_h, &sheet)?;
    eprintln!("wrote {} ({sheet_w}x{sheet_h})", out.display());
    Ok(())
}
