//! Which vector kernels run: the AVX2 ones where the CPU has them (`auto`, the default), or the
//! portable twins of every one of them (the 8-wide slab test, the 4-triangle test, the packets'
//! 8-lane shape tests and shear, a rect light's sample lanes, and the 8-, 4- and 1-point Sobol
//! kernels), which give the same bits.
//!
//! Set by the environment variable `GLINT_KERNELS` (`auto` or `portable`, read once) or by
//! [`set_kernels`], which wins over it. BVHs pick their kernels when they are built, so set the
//! switch before building a scene. The choice never changes an image or a checkpoint's identity;
//! it exists to prove that, and to measure what the vector kernels gain.

use std::sync::atomic::{AtomicU8, Ordering};

/// The environment variable that selects the kernels.
pub const KERNELS_VARIABLE: &str = "GLINT_KERNELS";

/// A kernel selection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernels {
    /// AVX2 and FMA kernels where the CPU has them, else the portable ones.
    Auto,
    /// The portable kernels everywhere.
    Portable,
}

impl Kernels {
    /// Parses `auto` or `portable`.
    pub fn parse(text: &str) -> Result<Kernels, String> {
        match text {
            "auto" => Ok(Kernels::Auto),
            "portable" => Ok(Kernels::Portable),
            other => Err(format!(
                "{KERNELS_VARIABLE} must be `auto` or `portable`, got `{other}`"
            )),
        }
    }

    /// The selection `GLINT_KERNELS` asks for (`Auto` when it is unset or empty).
    pub fn from_env() -> Result<Kernels, String> {
        match std::env::var(KERNELS_VARIABLE) {
            Ok(text) if !text.is_empty() => Kernels::parse(&text),
            _ => Ok(Kernels::Auto),
        }
    }
}

const UNSET: u8 = 0;
const AUTO: u8 = 1;
const PORTABLE: u8 = 2;

static SELECTED: AtomicU8 = AtomicU8::new(UNSET);

/// Selects the kernels for every BVH built from now on and every Sobol sample drawn.
pub fn set_kernels(kernels: Kernels) {
    let value = match kernels {
        Kernels::Auto => AUTO,
        Kernels::Portable => PORTABLE,
    };
    SELECTED.store(value, Ordering::Relaxed);
}

/// The current selection (from [`set_kernels`], else `GLINT_KERNELS`; an unknown value there
/// counts as `auto`, and the command line refuses it).
pub fn kernels() -> Kernels {
    match SELECTED.load(Ordering::Relaxed) {
        PORTABLE => Kernels::Portable,
        AUTO => Kernels::Auto,
        _ => {
            let chosen = Kernels::from_env().unwrap_or(Kernels::Auto);
            // another thread may have called set_kernels meanwhile: it wins
            let _ = SELECTED.compare_exchange(
                UNSET,
                match chosen {
                    Kernels::Auto => AUTO,
                    Kernels::Portable => PORTABLE,
                },
                Ordering::Relaxed,
                Ordering::Relaxed,
            );
            kernels()
        }
    }
}

/// True when the AVX2 kernels may run: the CPU has AVX2 and FMA and they are not switched off.
#[inline]
pub(crate) fn avx2_enabled() -> bool {
    crate::math::avx2_available() && kernels() == Kernels::Auto
}

/// The name of the kernels that run: `"avx2"` or `"portable"`.
pub fn active_kernels() -> &'static str {
    if avx2_enabled() {
        "avx2"
    } else {
        "portable"
    }
}
