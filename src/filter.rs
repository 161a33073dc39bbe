//! Reconstruction filters (temporary box-only version; being replaced).
use crate::math::Vec2;
use serde::Deserialize;

/// Which filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FilterKind {
    /// Box.
    #[default]
    Box,
    /// Tent.
    Tent,
    /// Gaussian.
    Gaussian,
    /// Mitchell.
    Mitchell,
}

/// A filter.
#[derive(Clone, Debug)]
pub struct Filter {
    radius: f32,
}

/// One filter sample.
pub struct FilterSample {
    /// Offset from the pixel centre.
    pub offset: Vec2,
    /// f/pdf.
    pub weight: f32,
}

impl Filter {
    /// A filter.
    pub fn new(_kind: FilterKind, radius: Option<f32>) -> Self {
        Filter {
            radius: radius.unwrap_or(0.5),
        }
    }
    /// Draws an offset.
    pub fn sample(&self, u: Vec2) -> FilterSample {
        FilterSample {
            offset: (u * 2.0 - 1.0) * self.radius,
            weight: 1.0,
        }
    }
}
