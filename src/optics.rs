//! Mirror reflection, Snell refraction and glossy lobes: the geometry of the lecture's secondary rays.

use crate::math::{Frame, Vec2, Vec3};

/// Mirror direction `r = d − 2(d·n)n` (works for either orientation of `n`).
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// The transmitted direction by the lecture's formula
/// `t = η_i(d − (n·d)n)/η_t − sqrt(1 − η_i²(1 − (d·n)²)/η_t²)·n`, for unit `d` arriving on the side
/// `n` faces (`d·n < 0`). `None` under total internal reflection (the square root is imaginary),
/// and also when an absurd index ratio (one that overflows `f32`, such as 1e38) leaves no finite
/// direction: the light is then reflected, never sent on as NaN.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta_i: f32, eta_t: f32) -> Option<Vec3> {
    let cos_i = d.dot(n);
    let ratio = eta_i / eta_t;
    let k = 1.0 - ratio * ratio * (1.0 - cos_i * cos_i);
    // NaN (from `∞ · 0` at normal incidence) counts as no transmission too
    if k < 0.0 || k.is_nan() {
        return None;
    }
    let t = ((d - cos_i * n) * ratio - k.sqrt() * n).normalize();
    t.is_finite().then_some(t)
}

/// Converts the scene's `gloss` (≈ the RMS angle of the lobe, in radians) to the exponent `e` of a
/// power-cosine lobe `∝ cos^e α` around the ideal direction: `e = 2/gloss² − 2`, so that for small
/// gloss `E[α²] ≈ 2/(e + 2) = gloss²`; gloss ≥ 1 gives `e = 0`, a uniform hemisphere.
#[inline]
pub fn gloss_exponent(gloss: f32) -> f32 {
    if gloss <= 0.0 {
        f32::INFINITY
    } else {
        (2.0 / (gloss * gloss) - 2.0).max(0.0)
    }
}

/// Spreads `ideal` (unit) into a power-cosine lobe of exponent `exponent` using the sample `u`.
///
/// The result must stay on the side of the surface that `side` (a unit normal) points to: a sample
/// that falls on the other side is mirrored across the tangent plane. The mirroring is a bijection
/// of the lobe's lower part onto the upper half, so every sample keeps weight 1: the estimate is the
/// lobe's average radiance over the valid hemisphere, never darkened by lost rays nor brightened
/// by re-weighting.
#[inline]
pub fn glossy_direction(ideal: Vec3, exponent: f32, side: Vec3, u: Vec2) -> Vec3 {
    if !exponent.is_finite() {
        return ideal;
    }
    let local = crate::sampling::sample_power_cosine(u, exponent);
    let mut direction = Frame::from_z(ideal).to_world(local);
    let below = direction.dot(side);
    if below < 0.0 {
        direction -= 2.0 * below * side;
    }
    direction.normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflection_of_a_45_degree_ray() {
        let d = Vec3::new(1.0, -1.0, 0.0).normalize();
        let r = reflect(d, Vec3::Y);
        assert!((r - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
        assert_eq!(reflect(d, -Vec3::Y), r, "orientation of n does not matter");
    }

    #[test]
    fn absurd_index_ratios_never_give_a_nan_direction() {
        let n = Vec3::Z;
        for d in [
            -Vec3::Z,
            Vec3::new(0.6, 0.0, -0.8),
            Vec3::new(1e-20, 0.0, -1.0).normalize(),
        ] {
            for (eta_i, eta_t) in [(1.0, 1e-38), (1e38, 1.0), (1.0, 3e38), (3e38, 1e-38)] {
                if let Some(t) = refract(d, n, eta_i, eta_t) {
                    assert!(
                        t.is_finite() && (t.length() - 1.0).abs() < 1e-5,
                        "{d} {eta_i} {eta_t}: {t}"
                    );
                }
            }
        }
    }

    #[test]
    fn refraction_obeys_snell_and_total_internal_reflection() {
        // 30° incidence into glass: sin φ = sin 30° / 1.5 = 1/3
        let theta = 30f32.to_radians();
        let d = Vec3::new(theta.sin(), -theta.cos(), 0.0);
        let t = refract(d, Vec3::Y, 1.0, 1.5).unwrap();
        assert!((t.x - 1.0 / 3.0).abs() < 1e-6, "sin φ = {}", t.x);
        assert!(t.y < 0.0 && (t.length() - 1.0).abs() < 1e-6);
        // at normal incidence the ray goes straight on
        assert!((refract(-Vec3::Y, Vec3::Y, 1.0, 1.5).unwrap() - -Vec3::Y).length() < 1e-6);
        // leaving glass: the critical angle is asin(1/1.5) = 41.81°
        let critical = (1.0f32 / 1.5).asin();
        let just_below = critical - 1e-3;
        let just_above = critical + 1e-3;
        let inside = |a: f32| Vec3::new(a.sin(), a.cos(), 0.0); // travelling up, normal facing down (inside)
        assert!(refract(inside(just_below), -Vec3::Y, 1.5, 1.0).is_some());
        assert!(
            refract(inside(just_above), -Vec3::Y, 1.5, 1.0).is_none(),
            "total internal reflection"
        );
        assert!((critical.to_degrees() - 41.81).abs() < 0.01);
        // ior 1 leaves the direction unchanged
        assert!((refract(d, Vec3::Y, 1.0, 1.0).unwrap() - d).length() < 1e-6);
    }

    #[test]
    fn glossy_directions_stay_above_the_surface_and_zero_gloss_is_ideal() {
        let ideal = Vec3::new(1.0, 0.05, 0.0).normalize(); // grazing reflection
        let e = gloss_exponent(0.5);
        for i in 0..64 {
            let u = Vec2::new((i as f32 + 0.5) / 64.0, ((i * 37) % 64) as f32 / 64.0);
            let d = glossy_direction(ideal, e, Vec3::Y, u);
            assert!(d.y >= 0.0 && (d.length() - 1.0).abs() < 1e-5);
        }
        assert_eq!(
            glossy_direction(ideal, gloss_exponent(0.0), Vec3::Y, Vec2::splat(0.3)),
            ideal
        );
        assert_eq!(gloss_exponent(1.0), 0.0);
        assert!((gloss_exponent(0.1) - 198.0).abs() < 1e-3);
    }
}
