//! Which vector kernels run: the AVX2 ones where the CPU has them (`auto`, the default), or the
//! portable twins of every one of them (the 8-wide slab test, the 4-triangle test, the packets'
//! 8-lane shape tests and shear, a rect light's sample lanes, and the 8-, 4- and 1-point Sobol
//! kernels), which give the same bits.
//!
//! The render path around the kernels (packet traversal and hit records, shading, light sampling,
//! the lockstep bounces) is compiled twice as well (`avx2_twin!`): for AVX2 and FMA, run with the
//! AVX2 kernels, and for the baseline CPU, run with the portable ones. The binary still runs on
//! any x86-64 CPU, and where the CPU has AVX2 the whole path gains what building for it would
//! give (three-operand instructions, the kernels inlined into their callers).
//!
//! Set by the environment variable `GLINT_KERNELS` (`auto` or `portable`, read once) or by
//! [`set_kernels`], which wins over it. BVHs pick their kernels when they are built, so set the
//! switch before building a scene. The choice never changes an image or a checkpoint's identity;
//! it exists to prove that, and to measure what the vector kernels gain.

use std::sync::atomic::{AtomicU8, Ordering};

/// Hints that the `count` items from `first` on will be read soon: one `prefetcht0` per cache
/// line they touch (SSE, so on every x86-64 CPU; a no-op elsewhere). The pointer need not be
/// valid: a prefetch never faults, and changes nothing but when the memory arrives.
#[inline(always)]
pub(crate) fn prefetch_items<T>(first: *const T, count: usize) {
    // Items aligned to whole lines start on one, so the compiler knows how many lines there are
    // (four straight prefetches for a node) instead of counting them per call.
    let skew = if std::mem::align_of::<T>() >= 64 {
        0
    } else {
        first as usize & 63
    };
    let lines = lines_touched(skew, count * std::mem::size_of::<T>());
    let first_line = (first as *const u8).wrapping_sub(skew);
    #[cfg(target_arch = "x86_64")]
    for line in 0..lines {
        // SAFETY: prefetching is a hint that never faults, whatever the address.
        unsafe {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            _mm_prefetch::<_MM_HINT_T0>(first_line.wrapping_add(64 * line) as *const i8);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (first_line, lines);
}

/// A value that a vector kernel stores in one piece and its caller reads back in parts (an 8-lane
/// result read lane by lane), aligned to 32 bytes so that the store never straddles a cache line.
/// A load cannot take its value from an earlier store that was split across two lines: it waits
/// until the store reaches the cache. Left at the alignment of its lanes (4 bytes), such an array
/// lands wherever the caller's stack frame puts it, and a change far away (a new field in a
/// caller) made one in four placements slow: mesh traversal ran 25-30% slower on coherent rays.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct VectorSpill<T>(pub(crate) T);

impl<T> std::ops::Deref for VectorSpill<T> {
    type Target = T;
    #[inline(always)]
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T> std::ops::DerefMut for VectorSpill<T> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut T {
        &mut self.0
    }
}

/// How many 64-byte cache lines `bytes` bytes touch when they start `skew` bytes into a line: a
/// run that does not start on a line boundary can span one line more than `bytes / 64` rounded
/// up.
#[inline(always)]
fn lines_touched(skew: usize, bytes: usize) -> usize {
    if bytes == 0 {
        0
    } else {
        (skew + bytes).div_ceil(64)
    }
}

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

/// Defines the method `$name` with the body given, compiled twice: for AVX2 and FMA (`$avx2`),
/// run when `$uses_avx2` holds, and for the baseline CPU (`$baseline`) otherwise; both copies
/// stay out of line, as one function called from several places.
///
/// The render path's own code (shading, light sampling, the packets' bookkeeping) is written
/// once; compiled for the vector instruction set it runs faster (three-operand instructions,
/// and the AVX2 kernels inlined into their callers), and it gives the same bits: the compiler
/// never fuses a multiply and an add, and every other instruction it may pick rounds as the
/// baseline one does. The baseline copy is what the portable kernel set runs, so the tests that
/// hold the two kernel sets to the same image hold these copies to it too.
///
/// The body is repeated in each copy, not called from it, so that the closures in it are
/// compiled with its copy's instruction set (a closure takes the target features of the
/// function it is written in); in it, `ThisCopy` names the copy ([`CodeCopy`]).
///
/// `$uses_avx2` must hold only where the CPU has AVX2 and FMA ([`avx2_enabled`] decides it).
macro_rules! avx2_twin {
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident $(<$lt:lifetime>)? (&$($self_lt:lifetime)? $self:ident
            $(, $arg:ident: $ty:ty)* $(,)?) $(-> $ret:ty)?
            => $avx2:ident, $baseline:ident if $uses_avx2:expr;
        $body:block
    ) => {
        $(#[$attr])*
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        $vis fn $name $(<$lt>)? (&$($self_lt)? $self $(, $arg: $ty)*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            if $uses_avx2 {
                // SAFETY: the flag holds only where the CPU has AVX2 and FMA.
                return unsafe { $self.$avx2($($arg),*) };
            }
            // elsewhere there is no AVX2 copy, and the flag is never set
            #[cfg(not(target_arch = "x86_64"))]
            let _ = $uses_avx2;
            $self.$baseline($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        unsafe fn $avx2 $(<$lt>)? (&$($self_lt)? $self $(, $arg: $ty)*) $(-> $ret)? {
            #[allow(dead_code)]
            type ThisCopy = crate::accel::kernels::Avx2Copy;
            $body
        }

        #[inline(never)]
        #[allow(clippy::too_many_arguments)]
        fn $baseline $(<$lt>)? (&$($self_lt)? $self $(, $arg: $ty)*) $(-> $ret)? {
            #[allow(dead_code)]
            type ThisCopy = crate::accel::kernels::BaselineCopy;
            $body
        }
    };
}
pub(crate) use avx2_twin;

/// Which copy of an [`avx2_twin`] body calls a helper: its type parameter (`ThisCopy` in the
/// body). Each copy then calls a helper of its own, with closures of its own, and so kernel
/// instances of its own, each called from one place, which the compiler inlines; shared by both
/// copies, they stay baseline code called from two places.
pub(crate) trait CodeCopy {}

/// The copy of a body compiled for AVX2 and FMA.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
pub(crate) enum Avx2Copy {}

/// The copy of a body compiled for the baseline CPU.
pub(crate) enum BaselineCopy {}

impl CodeCopy for Avx2Copy {}
impl CodeCopy for BaselineCopy {}

/// The name of the kernels that run: `"avx2"` or `"portable"`.
pub fn active_kernels() -> &'static str {
    if avx2_enabled() {
        "avx2"
    } else {
        "portable"
    }
}

#[cfg(test)]
mod tests {
    use super::{lines_touched, VectorSpill};

    #[test]
    fn a_vector_spill_never_straddles_a_cache_line() {
        // an 8-lane store into it stays within one 64-byte line wherever the value lands
        assert_eq!(std::mem::align_of::<VectorSpill<[f32; 8]>>(), 32);
        let spills = [VectorSpill([0.0f32; 8]); 3];
        let lonely = VectorSpill([[1.0f32; 8]; 3]);
        for address in spills
            .iter()
            .map(|s| s.as_ptr() as usize)
            .chain(lonely.iter().map(|lanes| lanes.as_ptr() as usize))
        {
            assert!(address % 64 + 32 <= 64, "{address:#x}");
        }
    }

    #[test]
    fn prefetches_cover_every_line_of_a_run_once() {
        // A node: 256 bytes on a line boundary is four lines.
        assert_eq!(lines_touched(0, 256), 4);
        // Two triangle packs (320 bytes) starting half way into a line touch six lines, not five.
        assert_eq!(lines_touched(32, 320), 6);
        // One pack (160 bytes) at the same place: three lines, the last holding bytes 128..192.
        assert_eq!(lines_touched(32, 160), 3);
        // One byte is one line, wherever it is; nothing is no line.
        assert_eq!(lines_touched(63, 1), 1);
        assert_eq!(lines_touched(32, 0), 0);
    }
}
