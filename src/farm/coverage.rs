//! What parts cover: boxes of pixels × samples, their overlaps, and what a set of parts leaves
//! uncovered, listed compactly.

use std::fmt;

use crate::render::Crop;

/// The samples `[samples.0, samples.1)` of every pixel in `crop`: what one part renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Coverage {
    /// The pixel window `[x0, x1) × [y0, y1)`.
    pub crop: Crop,
    /// The sample range `[a, b)`.
    pub samples: (u32, u32),
}

impl Coverage {
    /// The whole of a `width × height` render at `spp` samples.
    pub fn full(width: u32, height: u32, spp: u32) -> Self {
        Coverage {
            crop: Crop {
                x0: 0,
                y0: 0,
                x1: width,
                y1: height,
            },
            samples: (0, spp),
        }
    }

    /// True when no pixel sample is covered.
    pub fn is_empty(&self) -> bool {
        self.crop.x0 >= self.crop.x1
            || self.crop.y0 >= self.crop.y1
            || self.samples.0 >= self.samples.1
    }

    /// Pixel samples covered.
    pub fn volume(&self) -> u128 {
        if self.is_empty() {
            return 0;
        }
        let c = &self.crop;
        (c.x1 - c.x0) as u128 * (c.y1 - c.y0) as u128 * (self.samples.1 - self.samples.0) as u128
    }

    /// Pixels in the window.
    pub fn pixels(&self) -> u64 {
        let c = &self.crop;
        (c.x1.saturating_sub(c.x0)) as u64 * (c.y1.saturating_sub(c.y0)) as u64
    }

    /// The common part of two coverages (possibly empty).
    pub fn intersection(&self, other: &Coverage) -> Coverage {
        let (a, b) = (&self.crop, &other.crop);
        Coverage {
            crop: Crop {
                x0: a.x0.max(b.x0),
                y0: a.y0.max(b.y0),
                x1: a.x1.min(b.x1),
                y1: a.y1.min(b.y1),
            },
            samples: (
                self.samples.0.max(other.samples.0),
                self.samples.1.min(other.samples.1),
            ),
        }
    }

    /// True when some pixel has a sample index in both.
    pub fn overlaps(&self, other: &Coverage) -> bool {
        !self.intersection(other).is_empty()
    }

    /// `self` without `other`: at most six disjoint boxes.
    fn minus(&self, other: &Coverage) -> Vec<Coverage> {
        let cut = self.intersection(other);
        if cut.is_empty() {
            return vec![*self];
        }
        let mut out = Vec::new();
        let mut rest = *self;
        // along x, then y, then the samples: the slabs of `rest` before and after the cut, each
        // removed from `rest` as it is emitted
        for axis in AXES {
            let ((lo, hi), (cut_lo, cut_hi)) = (rest.axis(axis), cut.axis(axis));
            if lo < cut_lo {
                out.push(rest.with_axis(axis, (lo, cut_lo)));
            }
            if cut_hi < hi {
                out.push(rest.with_axis(axis, (cut_hi, hi)));
            }
            rest = rest.with_axis(axis, (cut_lo, cut_hi));
        }
        out
    }

    /// The half-open extent along `axis`.
    fn axis(&self, axis: Axis) -> (u32, u32) {
        let c = &self.crop;
        match axis {
            Axis::X => (c.x0, c.x1),
            Axis::Y => (c.y0, c.y1),
            Axis::Samples => self.samples,
        }
    }

    /// A copy with the extent along `axis` replaced.
    fn with_axis(&self, axis: Axis, (lo, hi): (u32, u32)) -> Coverage {
        let mut out = *self;
        match axis {
            Axis::X => (out.crop.x0, out.crop.x1) = (lo, hi),
            Axis::Y => (out.crop.y0, out.crop.y1) = (lo, hi),
            Axis::Samples => out.samples = (lo, hi),
        }
        out
    }
}

/// The three extents of a coverage: a box in (x, y, sample index).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Axis {
    X,
    Y,
    Samples,
}

const AXES: [Axis; 3] = [Axis::X, Axis::Y, Axis::Samples];

/// `X0,Y0,X1,Y1:A..B`, the syntax of `glint render --piece` (without the file name).
impl fmt::Display for Coverage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.crop;
        write!(
            f,
            "{},{},{},{}:{}..{}",
            c.x0, c.y0, c.x1, c.y1, self.samples.0, self.samples.1
        )
    }
}

/// The first pair of coverages (by index) that overlap, if any.
pub fn first_overlap(parts: &[Coverage]) -> Option<(usize, usize)> {
    // sorted by left edge, a part can only overlap those that start before it ends
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts[i].crop.x0);
    let mut found: Option<(usize, usize)> = None;
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if parts[j].crop.x0 >= parts[i].crop.x1 {
                break;
            }
            if parts[i].overlaps(&parts[j]) {
                let pair = (i.min(j), i.max(j));
                if found.is_none_or(|f| pair < f) {
                    found = Some(pair);
                }
            }
        }
    }
    found
}

/// What `full` has that none of `parts` covers, as disjoint boxes merged where they line up
/// (empty when the parts cover it all).
pub fn missing(full: Coverage, parts: &[Coverage]) -> Vec<Coverage> {
    let mut left = vec![full];
    for part in parts {
        if left.is_empty() {
            break;
        }
        left = left.iter().flat_map(|m| m.minus(part)).collect();
    }
    coalesce(left)
}

/// Joins boxes that share two extents and touch along the third, until none do.
fn coalesce(mut boxes: Vec<Coverage>) -> Vec<Coverage> {
    loop {
        let mut joined = false;
        'search: for i in 0..boxes.len() {
            for j in 0..boxes.len() {
                if i == j {
                    continue;
                }
                if let Some(union) = join(&boxes[i], &boxes[j]) {
                    boxes[i] = union;
                    boxes.swap_remove(j);
                    joined = true;
                    break 'search;
                }
            }
        }
        if !joined {
            break;
        }
    }
    boxes.sort_by_key(|b| (b.samples.0, b.crop.y0, b.crop.x0));
    boxes
}

/// `a ∪ b` when it is a box with `a` first along the joined axis.
fn join(a: &Coverage, b: &Coverage) -> Option<Coverage> {
    AXES.into_iter().find_map(|axis| {
        let others_agree = AXES
            .into_iter()
            .filter(|&other| other != axis)
            .all(|other| a.axis(other) == b.axis(other));
        let ((lo, touch), (from, hi)) = (a.axis(axis), b.axis(axis));
        (others_agree && touch == from).then(|| a.with_axis(axis, (lo, hi)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cov(x0: u32, y0: u32, x1: u32, y1: u32, a: u32, b: u32) -> Coverage {
        Coverage {
            crop: Crop { x0, y0, x1, y1 },
            samples: (a, b),
        }
    }

    #[test]
    fn overlap_needs_a_common_pixel_and_a_common_sample() {
        let a = cov(0, 0, 10, 10, 0, 8);
        assert!(a.overlaps(&cov(9, 9, 12, 12, 7, 9)));
        assert!(!a.overlaps(&cov(10, 0, 12, 10, 0, 8)), "touching edges");
        assert!(!a.overlaps(&cov(0, 0, 10, 10, 8, 16)), "next samples");
        assert_eq!(
            first_overlap(&[a, cov(10, 0, 20, 10, 0, 8), cov(5, 5, 6, 6, 3, 4)]),
            Some((0, 2))
        );
        assert_eq!(
            first_overlap(&[a, cov(0, 0, 10, 10, 8, 16), cov(10, 0, 20, 10, 0, 16)]),
            None
        );
    }

    #[test]
    fn nothing_is_missing_from_an_exact_cover_and_holes_are_listed_compactly() {
        let full = cov(0, 0, 64, 32, 0, 16);
        let exact = [
            cov(0, 0, 64, 16, 0, 16),
            cov(0, 16, 32, 32, 0, 16),
            cov(32, 16, 64, 32, 0, 4),
            cov(32, 16, 64, 32, 4, 16),
        ];
        assert!(missing(full, &exact).is_empty());
        let total: u128 = exact.iter().map(Coverage::volume).sum();
        assert_eq!(total, full.volume());
        // drop the bottom-right samples 4..16 and the left half of the top band
        let holes = missing(full, &[exact[1], exact[2], cov(32, 0, 64, 16, 0, 16)]);
        assert_eq!(
            holes,
            vec![cov(0, 0, 32, 16, 0, 16), cov(32, 16, 64, 32, 4, 16)],
            "{holes:?}"
        );
        assert_eq!(holes[0].to_string(), "0,0,32,16:0..16");
    }

    #[test]
    fn a_box_minus_its_centre_is_six_slabs_in_axis_order_and_joins_back() {
        let outer = cov(0, 0, 9, 9, 0, 9);
        let slabs = outer.minus(&cov(3, 3, 6, 6, 3, 6));
        assert_eq!(
            slabs,
            vec![
                cov(0, 0, 3, 9, 0, 9),
                cov(6, 0, 9, 9, 0, 9),
                cov(3, 0, 6, 3, 0, 9),
                cov(3, 6, 6, 9, 0, 9),
                cov(3, 3, 6, 6, 0, 3),
                cov(3, 3, 6, 6, 6, 9),
            ]
        );
        let volume: u128 = slabs.iter().map(Coverage::volume).sum();
        assert_eq!(volume, 9 * 9 * 9 - 3 * 3 * 3);
        assert_eq!(outer.minus(&cov(20, 0, 30, 9, 0, 9)), vec![outer]);
        // join: along each axis when the other two agree and the ends touch, never otherwise
        assert_eq!(
            join(&slabs[4], &cov(3, 3, 6, 6, 3, 6)),
            Some(cov(3, 3, 6, 6, 0, 6))
        );
        assert_eq!(
            join(&cov(0, 0, 3, 9, 0, 9), &cov(3, 0, 6, 9, 0, 9)),
            Some(cov(0, 0, 6, 9, 0, 9))
        );
        assert_eq!(
            join(&cov(3, 0, 6, 3, 0, 9), &cov(3, 3, 6, 9, 0, 9)),
            Some(cov(3, 0, 6, 9, 0, 9))
        );
        assert_eq!(join(&slabs[0], &slabs[1]), None, "a gap between them");
        assert_eq!(join(&slabs[1], &slabs[0]), None, "b before a");
        assert_eq!(join(&slabs[2], &slabs[4]), None, "two extents differ");
    }

    #[test]
    fn missing_regions_of_many_small_parts_stay_few() {
        // every other 16-pixel column of a 256 x 16 image at 8 spp
        let full = cov(0, 0, 256, 16, 0, 8);
        let parts: Vec<Coverage> = (0..8)
            .map(|i| cov(i * 32, 0, i * 32 + 16, 16, 0, 8))
            .collect();
        let holes = missing(full, &parts);
        assert_eq!(holes.len(), 8);
        let lost: u128 = holes.iter().map(Coverage::volume).sum();
        assert_eq!(lost, full.volume() / 2);
        // and a part given twice changes nothing
        let mut twice = parts.clone();
        twice.extend(parts);
        assert_eq!(missing(full, &twice), holes);
    }
}
