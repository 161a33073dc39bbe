//! The checked scalar and vector values every table uses: finite points and vectors, unit
//! directions, non-negative colours, positive and non-negative numbers.

use super::schema::Triple;
use super::{Loader, Result};
use crate::color::Color;
use crate::math::Vec3;

type Span = Option<std::ops::Range<usize>>;

impl Loader<'_> {
    pub(super) fn finite(&self, span: Span, key: &str, v: Triple) -> Result<Vec3> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from_array(v))
        } else {
            // TOML numbers beyond ±3.4e38 also arrive here, rounded to inf by the f32 conversion
            Err(self.invalid(
                span,
                key,
                format!("must be finite numbers within ±3.4e38, got {v:?}"),
            ))
        }
    }

    pub(super) fn point(&self, span: Span, key: &str, v: Triple) -> Result<Vec3> {
        self.finite(span, key, v)
    }

    pub(super) fn vector(&self, span: Span, key: &str, v: Triple) -> Result<Vec3> {
        self.finite(span, key, v)
    }

    pub(super) fn direction(&self, span: Span, key: &str, v: Triple) -> Result<Vec3> {
        let d = self.finite(span.clone(), key, v)?;
        unit_vector(d).ok_or_else(|| {
            self.invalid(
                span,
                key,
                format!("must be a non-zero direction, got {v:?}"),
            )
        })
    }

    pub(super) fn color(&self, span: Span, key: &str, v: Triple) -> Result<Color> {
        let c = self.finite(span.clone(), key, v)?;
        if c.min_element() < 0.0 {
            return Err(self.invalid(
                span,
                key,
                format!("colour components must be non-negative, got {v:?}"),
            ));
        }
        Ok(c)
    }

    pub(super) fn positive(&self, span: Span, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                span,
                key,
                format!("must be a positive finite number, got {v}"),
            ))
        }
    }

    pub(super) fn non_negative(&self, span: Span, key: &str, v: f32) -> Result<f32> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                span,
                key,
                format!("must be a non-negative finite number, got {v}"),
            ))
        }
    }
}

/// `v / |v|` for any finite non-zero `v`: scaling by the largest component first keeps `|v|` from
/// overflowing (`[3e38, 3e38, 0]`) or underflowing (`[1e-30, 1e-30, 0]`) in f32.
pub(super) fn unit_vector(v: Vec3) -> Option<Vec3> {
    let largest = v.abs().max_element();
    if !(largest.is_finite() && largest > 0.0) {
        return None;
    }
    let scaled = v / largest;
    Some(scaled / scaled.length())
}
