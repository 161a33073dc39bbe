//! The integrator's count of the rays it traces, by kind (render statistics, heat maps, AOVs).

/// Rays traced, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RayCounters {
    /// Primary rays.
    pub camera: u64,
    /// Shadow (any-hit) rays.
    pub shadow: u64,
    /// Mirror and glossy reflection rays, including the Fresnel-reflected part at dielectrics.
    pub reflection: u64,
    /// Refracted rays.
    pub refraction: u64,
    /// Of the shadow rays, those towards emissive surfaces (materials with `ke`): a subset of
    /// `shadow`, not added to the total again.
    pub emitter: u64,
    /// Shadow rays towards the environment light: a subset of `shadow`, not added to the total
    /// again.
    pub environment: u64,
}

impl RayCounters {
    /// Adds another set of counts.
    pub fn add(&mut self, other: &RayCounters) {
        self.camera += other.camera;
        self.shadow += other.shadow;
        self.reflection += other.reflection;
        self.refraction += other.refraction;
        self.emitter += other.emitter;
        self.environment += other.environment;
    }

    /// All rays.
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflection + self.refraction
    }
}
