//! Arbitrary output variables (AOVs): per-pixel albedo, normal, depth, position, object and
//! material ids, sample count, variance and ray cost, kept beside the film in exact sums.
//!
//! `glint render … --aov albedo,normal,depth` asks for them ([`AovSet::parse`]). Each camera
//! sample that the film receives also goes through a small first-hit tracer
//! ([`crate::aov_trace`]) along the *same* camera ray, and its values are added with the sample's
//! filter weight into 128-bit fixed-point sums, like the film's ([`crate::film`]). So the AOVs are
//! filtered like the image, and exact — bit for bit — across thread counts, tile orders, resumed
//! checkpoints, crop windows and sample ranges: integer addition is associative.
//!
//! What each holds (see `docs/aov.md`):
//! - `albedo` (`albedo.R/G/B`): the diffuse colour `kd` at the first non-specular hit, following
//!   perfect mirrors and clear glass (gloss 0, `km + kt` brighter than `kd`) as denoisers expect;
//!   0 for rays that leave.
//! - `normal` (`N.X/Y/Z`): the world-space shading normal there, facing the ray; 0 for misses.
//! - `depth` (`Z`): the distance from the camera ray's origin to the first hit (rays are unit
//!   length, so this is `t`), averaged over the samples that hit; `+∞` where none did.
//! - `position` (`P.X/Y/Z`): the world-space first hit point, averaged like depth; `+∞` where none hit.
//! - `object`, `material`: the index of the top-level object ([`crate::scene::Scene::objects`])
//!   and of the material seen through the pixel centre (an id has no average, so it is not
//!   filtered); `-1` for the background.
//! - `samples`: the pixel's sample count.
//! - `variance` (`variance.R/G/B`): the variance of the pixel's estimate (of the mean), from the
//!   per-sample values `x = w·L`: `(Σx² − (Σx)²/N) / (N(N−1))`, 0 below two samples.
//! - `cost`: the rays the integrator traced for the pixel, summed over its samples (the delta of
//!   [`crate::integrator::RayCounters::total`] around each sample; AOV rays are not counted).

use std::fmt;

use crate::color::Color;
use crate::film::{to_fixed, Film, FIXED_ONE};
use crate::math::Vec3;

/// One kind of AOV.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// First non-specular hit's diffuse colour.
    Albedo,
    /// First non-specular hit's shading normal.
    Normal,
    /// Distance to the first hit.
    Depth,
    /// World position of the first hit.
    Position,
    /// Top-level object index at the pixel centre.
    Object,
    /// Material index at the pixel centre.
    Material,
    /// Samples per pixel.
    Samples,
    /// Variance of the pixel estimate.
    Variance,
    /// Rays traced per pixel.
    Cost,
}

impl Aov {
    /// Every kind, in the order their channels are written.
    pub const ALL: [Aov; 9] = [
        Aov::Albedo,
        Aov::Normal,
        Aov::Depth,
        Aov::Position,
        Aov::Object,
        Aov::Material,
        Aov::Samples,
        Aov::Variance,
        Aov::Cost,
    ];

    /// The name on the command line and in PNG file names.
    pub fn name(self) -> &'static str {
        match self {
            Aov::Albedo => "albedo",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
            Aov::Position => "position",
            Aov::Object => "object",
            Aov::Material => "material",
            Aov::Samples => "samples",
            Aov::Variance => "variance",
            Aov::Cost => "cost",
        }
    }

    /// The EXR channel names of this AOV.
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            Aov::Normal => &["N.X", "N.Y", "N.Z"],
            Aov::Depth => &["Z"],
            Aov::Position => &["P.X", "P.Y", "P.Z"],
            Aov::Object => &["object"],
            Aov::Material => &["material"],
            Aov::Samples => &["samples"],
            Aov::Variance => &["variance.R", "variance.G", "variance.B"],
            Aov::Cost => &["cost"],
        }
    }

    fn bit(self) -> u16 {
        1 << Aov::ALL.iter().position(|&a| a == self).unwrap_or(0)
    }
}

/// A set of AOVs (empty by default: no AOV work at all).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct AovSet(u16);

impl AovSet {
    /// No AOVs.
    pub const EMPTY: AovSet = AovSet(0);

    /// Parses a comma-separated list such as `albedo,normal,depth` (`all` for every kind).
    pub fn parse(text: &str) -> Result<AovSet, String> {
        let mut set = AovSet::EMPTY;
        for word in text.split(',').map(str::trim) {
            if word.eq_ignore_ascii_case("all") {
                set = AovSet::all();
                continue;
            }
            match Aov::ALL
                .iter()
                .find(|a| a.name().eq_ignore_ascii_case(word))
            {
                Some(&aov) => set = set.with(aov),
                None => {
                    let known: Vec<&str> = Aov::ALL.iter().map(|a| a.name()).collect();
                    return Err(format!(
                        "unknown AOV `{word}` (known: {}, or all)",
                        known.join(", ")
                    ));
                }
            }
        }
        Ok(set)
    }

    /// Every AOV.
    pub fn all() -> AovSet {
        Aov::ALL.iter().fold(AovSet::EMPTY, |s, &a| s.with(a))
    }

    /// The set with `aov` added.
    pub fn with(self, aov: Aov) -> AovSet {
        AovSet(self.0 | aov.bit())
    }

    /// True when `aov` is in the set.
    pub fn contains(self, aov: Aov) -> bool {
        self.0 & aov.bit() != 0
    }

    /// True for the empty set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The kinds in the set, in [`Aov::ALL`] order.
    pub fn iter(self) -> impl Iterator<Item = Aov> {
        Aov::ALL.into_iter().filter(move |&a| self.contains(a))
    }

    /// The set as a bit mask (checkpoints and parts store it).
    pub fn bits(self) -> u16 {
        self.0
    }

    /// The set from [`AovSet::bits`]; `None` for bits naming no AOV.
    pub fn from_bits(bits: u16) -> Option<AovSet> {
        (bits & !AovSet::all().0 == 0).then_some(AovSet(bits))
    }

    /// True when a first-hit trace per sample is needed.
    pub(crate) fn needs_trace(self) -> bool {
        [Aov::Albedo, Aov::Normal, Aov::Depth, Aov::Position]
            .iter()
            .any(|&a| self.contains(a))
    }

    /// True when the pixel-centre ids are needed.
    pub(crate) fn needs_ids(self) -> bool {
        self.contains(Aov::Object) || self.contains(Aov::Material)
    }
}

impl fmt::Display for AovSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.iter().map(Aov::name).collect();
        if names.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&names.join(","))
        }
    }
}

/// Fixed-point scale of the squared samples of the variance: finer than the film's 2^-40, so
/// that dim pixels keep their variance (a square of 10^-3 is 10^-6).
const SQUARE_ONE: f64 = (1u64 << 56) as f64;

/// Largest squared sample kept: 2^20 samples of it at [`SQUARE_ONE`] stay below 2^127.
const MAX_SQUARE: f64 = 1e15;

/// Where each AOV's sums sit among a pixel's fixed-point channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layout {
    albedo: Option<usize>,
    normal: Option<usize>,
    depth: Option<usize>,
    position: Option<usize>,
    /// Σw over the samples that hit something (the denominator of depth and position).
    hit_weight: Option<usize>,
    variance: Option<usize>,
    /// Fixed-point channels per pixel.
    fixed: usize,
    /// Id slots per pixel (object, then material, as requested).
    ids: usize,
    object: Option<usize>,
    material: Option<usize>,
}

impl Layout {
    fn of(set: AovSet) -> Layout {
        let mut fixed = 0;
        let mut take = |on: bool, n: usize| {
            on.then(|| {
                fixed += n;
                fixed - n
            })
        };
        let albedo = take(set.contains(Aov::Albedo), 3);
        let normal = take(set.contains(Aov::Normal), 3);
        let depth = take(set.contains(Aov::Depth), 1);
        let position = take(set.contains(Aov::Position), 3);
        let hit_weight = take(set.contains(Aov::Depth) || set.contains(Aov::Position), 1);
        let variance = take(set.contains(Aov::Variance), 3);
        let mut ids = 0;
        let mut slot = |on: bool| {
            on.then(|| {
                ids += 1;
                ids - 1
            })
        };
        let object = slot(set.contains(Aov::Object));
        let material = slot(set.contains(Aov::Material));
        Layout {
            albedo,
            normal,
            depth,
            position,
            hit_weight,
            variance,
            fixed,
            ids,
            object,
            material,
        }
    }
}

/// What the first-hit tracer found for one camera sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AovSample {
    /// Diffuse colour at the first non-specular hit (0 when the path leaves the scene).
    pub albedo: Color,
    /// Shading normal there, facing the ray (0 when the path leaves).
    pub normal: Vec3,
    /// Distance to and position of the first hit, if any.
    pub first_hit: Option<(f32, Vec3)>,
}

/// Id value stored for a pixel whose ids are not computed yet (ids are stored + 2).
const ID_UNSET: u32 = 0;
/// Id value stored for the background.
const ID_NONE: u32 = 1;

/// Exact per-pixel AOV sums over a width × height grid (the whole image, one tile's block, or a
/// farm part's crop window at an origin, see [`AovFilm::window`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AovFilm {
    set: AovSet,
    layout: Layout,
    /// Image coordinates of the grid's top-left pixel (`(0, 0)` but for windows).
    origin: (u32, u32),
    width: u32,
    height: u32,
    fixed: Vec<i128>,
    /// Per pixel and id slot: 0 unset, 1 background, id + 2.
    ids: Vec<u32>,
    /// Per pixel: rays traced, when [`Aov::Cost`] is in the set.
    cost: Vec<u64>,
}

impl AovFilm {
    /// Bytes an AOV film of `set` over `width × height` pixels needs (saturating).
    pub fn bytes_for(set: AovSet, width: u32, height: u32) -> u64 {
        let layout = Layout::of(set);
        let per_pixel =
            layout.fixed * 16 + layout.ids * 4 + if set.contains(Aov::Cost) { 8 } else { 0 };
        (width as u64 * height as u64).saturating_mul(per_pixel as u64)
    }

    /// Empty sums for `set` over `width × height` pixels.
    pub fn new(set: AovSet, width: u32, height: u32) -> AovFilm {
        AovFilm::window(set, 0, 0, width, height)
    }

    /// Empty sums for `set` over the `width × height` window whose top-left pixel is `(x0, y0)`
    /// of the image: [`AovFilm::merge_block`] then takes image coordinates, so that a farm part
    /// holds the sums of its crop alone.
    pub fn window(set: AovSet, x0: u32, y0: u32, width: u32, height: u32) -> AovFilm {
        let layout = Layout::of(set);
        let pixels = width as usize * height as usize;
        AovFilm {
            set,
            layout,
            origin: (x0, y0),
            width,
            height,
            fixed: vec![0; pixels * layout.fixed],
            ids: vec![ID_UNSET; pixels * layout.ids],
            cost: vec![0; if set.contains(Aov::Cost) { pixels } else { 0 }],
        }
    }

    /// The AOVs kept.
    pub fn set(&self) -> AovSet {
        self.set
    }

    /// Image coordinates of the top-left pixel (`(0, 0)` but for [`AovFilm::window`]).
    pub fn origin(&self) -> (u32, u32) {
        self.origin
    }

    /// True when pixel `(x, y)` of the image lies in the grid.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        let (x0, y0) = self.origin;
        x >= x0 && y >= y0 && x - x0 < self.width && y - y0 < self.height
    }

    /// The row-major index of image pixel `(x, y)`, which must lie in the grid.
    pub fn index_of(&self, x: u32, y: u32) -> usize {
        debug_assert!(self.contains(x, y));
        ((y - self.origin.1) * self.width + x - self.origin.0) as usize
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Fixed-point channels per pixel (for serialisation).
    pub fn fixed_per_pixel(&self) -> usize {
        self.layout.fixed
    }

    /// Id slots per pixel (for serialisation).
    pub fn ids_per_pixel(&self) -> usize {
        self.layout.ids
    }

    /// The fixed-point sums, `fixed_per_pixel` per pixel, row-major.
    pub fn fixed_sums(&self) -> &[i128] {
        &self.fixed
    }

    /// Mutable fixed-point sums (for deserialisation).
    pub fn fixed_sums_mut(&mut self) -> &mut [i128] {
        &mut self.fixed
    }

    /// The stored ids (0 unset, 1 background, id + 2), `ids_per_pixel` per pixel.
    pub fn id_slots(&self) -> &[u32] {
        &self.ids
    }

    /// Mutable stored ids (for deserialisation).
    pub fn id_slots_mut(&mut self) -> &mut [u32] {
        &mut self.ids
    }

    /// Rays per pixel (empty unless [`Aov::Cost`] is kept).
    pub fn cost(&self) -> &[u64] {
        &self.cost
    }

    /// Mutable rays per pixel (for deserialisation).
    pub fn cost_mut(&mut self) -> &mut [u64] {
        &mut self.cost
    }

    /// Adds one camera sample of pixel `index` (row-major in this grid): the traced values (if
    /// traced), the sample's radiance and filter weight, and the rays the integrator traced.
    /// Non-finite samples add nothing, as on the film.
    #[inline]
    pub fn add_sample(
        &mut self,
        index: usize,
        traced: Option<&AovSample>,
        radiance: Color,
        weight: f32,
        rays: u64,
    ) {
        if let Some(cost) = self.cost.get_mut(index) {
            *cost = cost.saturating_add(rays);
        }
        let l = self.layout;
        if l.fixed == 0 || !weight.is_finite() {
            return;
        }
        let sums = &mut self.fixed[index * l.fixed..(index + 1) * l.fixed];
        let add = |sums: &mut [i128], at: usize, values: &[f32]| {
            if values.iter().all(|v| v.is_finite()) {
                for (c, value) in values.iter().enumerate() {
                    sums[at + c] = sums[at + c].saturating_add(to_fixed(value * weight));
                }
            }
        };
        if let Some(s) = traced {
            if let Some(at) = l.albedo {
                add(sums, at, &s.albedo.to_array());
            }
            if let Some(at) = l.normal {
                add(sums, at, &s.normal.to_array());
            }
            if let Some((depth, position)) = s.first_hit {
                if depth.is_finite() && position.is_finite() {
                    if let Some(at) = l.depth {
                        add(sums, at, &[depth]);
                    }
                    if let Some(at) = l.position {
                        add(sums, at, &position.to_array());
                    }
                    if let Some(at) = l.hit_weight {
                        add(sums, at, &[1.0]);
                    }
                }
            }
        }
        if let Some(at) = l.variance {
            let x = radiance * weight;
            if x.is_finite() {
                for (c, v) in x.to_array().into_iter().enumerate() {
                    let square = ((v as f64) * (v as f64)).min(MAX_SQUARE) * SQUARE_ONE;
                    sums[at + c] = sums[at + c].saturating_add(square.round() as i128);
                }
            }
        }
    }

    /// Records the pixel-centre ids of pixel `index` (`None`: the background). Idempotent: every
    /// pass computes the same ids, so a value already there is kept.
    #[inline]
    pub fn set_ids(&mut self, index: usize, object_material: Option<(u32, u32)>) {
        let l = self.layout;
        let slots = &mut self.ids[index * l.ids..(index + 1) * l.ids];
        let stored = |id: Option<u32>| id.map_or(ID_NONE, |i| i.saturating_add(2));
        if let Some(at) = l.object {
            if slots[at] == ID_UNSET {
                slots[at] = stored(object_material.map(|(o, _)| o));
            }
        }
        if let Some(at) = l.material {
            if slots[at] == ID_UNSET {
                slots[at] = stored(object_material.map(|(_, m)| m));
            }
        }
    }

    /// True when pixel `index` has no ids yet.
    pub fn ids_missing(&self, index: usize) -> bool {
        self.layout.ids > 0 && self.ids[index * self.layout.ids] == ID_UNSET
    }

    fn merge_pixel(&mut self, to: usize, other: &AovFilm, from: usize) {
        let n = self.layout.fixed;
        for c in 0..n {
            let a = &mut self.fixed[to * n + c];
            *a = a.saturating_add(other.fixed[from * n + c]);
        }
        let k = self.layout.ids;
        for c in 0..k {
            if self.ids[to * k + c] == ID_UNSET {
                self.ids[to * k + c] = other.ids[from * k + c];
            }
        }
        if !self.cost.is_empty() {
            self.cost[to] = self.cost[to].saturating_add(other.cost[from]);
        }
    }

    /// Adds a block (a tile's sums, same set) at image pixel `(x0, y0)`.
    pub fn merge_block(&mut self, x0: u32, y0: u32, block: &AovFilm) {
        debug_assert_eq!(self.set, block.set);
        for y in 0..block.height {
            for x in 0..block.width {
                let to = self.index_of(x0 + x, y0 + y);
                self.merge_pixel(to, block, (y * block.width + x) as usize);
            }
        }
    }

    /// Adds the stored sums of one pixel (`fixed_per_pixel` sums, `ids_per_pixel` id slots and
    /// the ray count, as [`AovFilm::fixed_sums`], [`AovFilm::id_slots`] and [`AovFilm::cost`]
    /// hold them) to pixel `index`, as merging a block would: sums add, a set id is kept.
    pub fn add_stored(&mut self, index: usize, fixed: &[i128], ids: &[u32], rays: u64) {
        let n = self.layout.fixed;
        for (a, &b) in self.fixed[index * n..(index + 1) * n].iter_mut().zip(fixed) {
            *a = a.saturating_add(b);
        }
        let k = self.layout.ids;
        for (a, &b) in self.ids[index * k..(index + 1) * k].iter_mut().zip(ids) {
            if *a == ID_UNSET {
                *a = b;
            }
        }
        if let Some(cost) = self.cost.get_mut(index) {
            *cost = cost.saturating_add(rays);
        }
    }

    /// Adds another AOV film of the same set and size (ids: the first one set wins; they agree).
    pub fn merge(&mut self, other: &AovFilm) {
        assert_eq!(
            (self.set, self.width, self.height),
            (other.set, other.width, other.height),
            "AOV films must match"
        );
        for i in 0..(self.width * self.height) as usize {
            self.merge_pixel(i, other, i);
        }
    }

    /// The AOV images, resolved against the film of the same render (which holds the weights and
    /// sample counts): one [`AovLayer`] per kind, in [`Aov::ALL`] order.
    pub fn resolve(&self, film: &Film) -> Vec<AovLayer> {
        assert_eq!((film.width(), film.height()), (self.width, self.height));
        let pixels = film.pixels();
        let l = self.layout;
        let n = l.fixed;
        let sum = |i: usize, at: usize| self.fixed[i * n + at] as f64;
        let mean = |i: usize, at: usize, channels: usize, denominator: f64, empty: f32| {
            (0..channels)
                .map(|c| {
                    if denominator == 0.0 {
                        empty
                    } else {
                        (sum(i, at + c) / denominator) as f32
                    }
                })
                .collect::<Vec<f32>>()
        };
        let mut layers = Vec::new();
        for aov in self.set.iter() {
            let mut data = Vec::with_capacity(pixels.len() * aov.channels().len());
            for (i, p) in pixels.iter().enumerate() {
                let weight = p.weight as f64;
                let hit_weight = l.hit_weight.map_or(0.0, |at| sum(i, at));
                let values: Vec<f32> = match aov {
                    Aov::Albedo => mean(i, l.albedo.unwrap_or(0), 3, weight, 0.0),
                    Aov::Normal => mean(i, l.normal.unwrap_or(0), 3, weight, 0.0),
                    Aov::Depth => mean(i, l.depth.unwrap_or(0), 1, hit_weight, f32::INFINITY),
                    Aov::Position => mean(i, l.position.unwrap_or(0), 3, hit_weight, f32::INFINITY),
                    Aov::Object | Aov::Material => {
                        let slot = if aov == Aov::Object {
                            l.object
                        } else {
                            l.material
                        };
                        let stored = self.ids[i * l.ids + slot.unwrap_or(0)];
                        vec![if stored < 2 {
                            -1.0
                        } else {
                            (stored - 2) as f32
                        }]
                    }
                    Aov::Samples => vec![p.count as f32],
                    Aov::Variance => {
                        let count = p.count as f64;
                        let at = l.variance.unwrap_or(0);
                        (0..3)
                            .map(|c| {
                                if p.count < 2 {
                                    return 0.0;
                                }
                                let s1 = p.rgb[c] as f64 / FIXED_ONE;
                                let s2 = sum(i, at + c) / SQUARE_ONE;
                                ((s2 - s1 * s1 / count).max(0.0) / (count * (count - 1.0))) as f32
                            })
                            .collect()
                    }
                    Aov::Cost => vec![self.cost[i] as f32],
                };
                data.extend(values);
            }
            layers.push(AovLayer { aov, data });
        }
        layers
    }
}

/// One resolved AOV: its values, `aov.channels().len()` per pixel, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct AovLayer {
    /// Which AOV.
    pub aov: Aov,
    /// Interleaved channel values.
    pub data: Vec<f32>,
}

impl AovLayer {
    /// Channels per pixel.
    pub fn channels(&self) -> usize {
        self.aov.channels().len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::PixelSum;

    #[test]
    fn parsing_lists_kinds_and_refuses_unknown_names() {
        let set = AovSet::parse("albedo, Normal,depth").unwrap();
        assert!(set.contains(Aov::Albedo) && set.contains(Aov::Normal) && set.contains(Aov::Depth));
        assert!(!set.contains(Aov::Cost));
        assert_eq!(set.to_string(), "albedo,normal,depth");
        assert_eq!(AovSet::parse("all").unwrap(), AovSet::all());
        let e = AovSet::parse("albedo,nromal").unwrap_err();
        assert!(e.contains("`nromal`") && e.contains("known: albedo"), "{e}");
        assert_eq!(AovSet::from_bits(AovSet::all().bits()), Some(AovSet::all()));
        assert_eq!(AovSet::from_bits(1 << 12), None);
    }

    #[test]
    fn sums_resolve_to_weighted_means_and_the_variance_of_the_mean() {
        let set = AovSet::all();
        let mut aov = AovFilm::new(set, 1, 1);
        let mut film = Film::new(1, 1);
        // two samples: one hits at distance 2, one misses
        let hit = AovSample {
            albedo: Color::new(0.5, 0.25, 1.0),
            normal: Vec3::Z,
            first_hit: Some((2.0, Vec3::new(1.0, 2.0, 3.0))),
        };
        let miss = AovSample::default();
        for (s, l) in [(hit, Color::splat(1.0)), (miss, Color::splat(3.0))] {
            film.pixel_mut(0, 0).add_sample(l, 1.0);
            aov.add_sample(0, Some(&s), l, 1.0, 5);
        }
        aov.set_ids(0, Some((3, 1)));
        aov.set_ids(0, None); // later passes keep the first ids
        let layers = aov.resolve(&film);
        let get = |a: Aov| layers.iter().find(|l| l.aov == a).unwrap().data.clone();
        assert_eq!(get(Aov::Albedo), vec![0.25, 0.125, 0.5]);
        assert_eq!(get(Aov::Normal), vec![0.0, 0.0, 0.5]);
        assert_eq!(get(Aov::Depth), vec![2.0], "depth averages over hits only");
        assert_eq!(get(Aov::Position), vec![1.0, 2.0, 3.0]);
        assert_eq!(get(Aov::Object), vec![3.0]);
        assert_eq!(get(Aov::Material), vec![1.0]);
        assert_eq!(get(Aov::Samples), vec![2.0]);
        // x = 1, 3: sample variance 2, of the mean 2/2 = 1
        assert_eq!(get(Aov::Variance), vec![1.0, 1.0, 1.0]);
        assert_eq!(get(Aov::Cost), vec![10.0]);
        // a pixel no sample hit: depth and position are infinite, ids the background
        let mut empty = AovFilm::new(set, 1, 1);
        let mut f = Film::new(1, 1);
        f.pixel_mut(0, 0).add_sample(Color::ZERO, 1.0);
        empty.add_sample(0, Some(&miss), Color::ZERO, 1.0, 1);
        empty.set_ids(0, None);
        let layers = empty.resolve(&f);
        assert_eq!(layers[2].data, vec![f32::INFINITY]);
        assert_eq!(layers[4].data, vec![-1.0]);
        assert_eq!(layers[7].data, vec![0.0; 3], "one sample has no variance");
        assert_eq!(PixelSum::default().count, 0);
    }

    #[test]
    fn a_window_takes_image_coordinates_and_stored_sums_add_like_blocks() {
        let set = AovSet::parse("depth,cost,object").unwrap();
        let sample = AovSample {
            first_hit: Some((2.5, Vec3::ONE)),
            ..AovSample::default()
        };
        let mut tile = AovFilm::new(set, 2, 1);
        tile.add_sample(1, Some(&sample), Color::ONE, 1.0, 4);
        tile.set_ids(1, Some((6, 0)));
        // a 3 x 2 window at (10, 20) of the image: the tile at (11, 21) lands in its last row
        let mut window = AovFilm::window(set, 10, 20, 3, 2);
        window.merge_block(11, 21, &tile);
        assert_eq!((window.origin(), window.index_of(12, 21)), ((10, 20), 5));
        assert!(window.contains(12, 21) && !window.contains(13, 21) && !window.contains(9, 20));
        assert_eq!(window.cost(), &[0, 0, 0, 0, 0, 4]);
        let n = window.fixed_per_pixel();
        assert_eq!(n, 2, "depth and the hit weight");
        let (fixed, ids) = (
            window.fixed_sums()[5 * n..].to_vec(),
            window.id_slots()[5..].to_vec(),
        );
        assert_eq!(fixed, vec![to_fixed(2.5), FIXED_ONE as i128]);
        assert_eq!(ids, vec![8], "id 6 stored as 6 + 2");
        // adding the stored values again doubles the sums and keeps the first id
        window.add_stored(5, &fixed, &[3], 4);
        assert_eq!(
            window.fixed_sums()[5 * n..],
            [2 * to_fixed(2.5), 2 * FIXED_ONE as i128]
        );
        assert_eq!((window.id_slots()[5], window.cost()[5]), (8, 8));
    }

    #[test]
    fn blocks_merge_in_any_order_to_the_same_sums() {
        let set = AovSet::parse("albedo,depth,variance,cost,object").unwrap();
        let sample = |i: u32| AovSample {
            albedo: Color::splat(0.1 * i as f32),
            normal: Vec3::X,
            first_hit: Some((i as f32 * 0.37, Vec3::splat(i as f32))),
        };
        let block = |offset: u32| {
            let mut b = AovFilm::new(set, 2, 1);
            for i in 0..2 {
                b.add_sample(i, Some(&sample(offset + i as u32)), Color::ONE, 1.0, 3);
                b.set_ids(i, Some((offset, 0)));
            }
            b
        };
        let mut ab = AovFilm::new(set, 4, 1);
        ab.merge_block(0, 0, &block(1));
        ab.merge_block(2, 0, &block(2));
        ab.merge_block(0, 0, &block(7));
        let mut ba = AovFilm::new(set, 4, 1);
        ba.merge_block(0, 0, &block(7));
        ba.merge_block(2, 0, &block(2));
        ba.merge_block(0, 0, &block(1));
        // the fixed sums and costs agree exactly; ids are per pixel centre and agree in real
        // renders (here both blocks claim different ids only to show that the first one stays)
        assert_eq!(ab.fixed, ba.fixed);
        assert_eq!(ab.cost, vec![6, 6, 3, 3]);
        assert_eq!(AovFilm::bytes_for(set, 4, 1), 4 * (8 * 16 + 4 + 8));
    }
}
