//! The fixed-length arrays that hold a large mesh BVH's nodes and triangle packs: on Linux, memory
//! mapped for them alone, aligned to 2 MB and advised onto transparent huge pages before it is
//! first written; anywhere else, and for small arrays, a plain `Vec`.
//!
//! Why not advise a `Vec`'s allocation: an allocation that `malloc` serves from memory it has used
//! before (glibc keeps freed blocks below its mmap threshold, which grows to 32 MB after the first
//! large free) is already backed by 4 KB pages, and the advice changes nothing until `khugepaged`
//! gets round to it. That is what happened to the dragon's 13 MB of nodes from its second build on:
//! none of them sat on a huge page. A fresh mapping is faulted in after the advice, so every page
//! of it can be a huge one, and its 2 MB alignment loses no partial huge page at the start.

use rayon::prelude::*;
use std::fmt;
use std::mem::MaybeUninit;
use std::ops::Deref;
use std::ptr::NonNull;

/// Arrays smaller than this stay in a `Vec`: 4 KB pages already cover them in the TLB, and a
/// mapping of their own would take at least a 2 MB page each (many small meshes in a scene).
const MAPPED_MIN_BYTES: usize = 4 << 20;

/// A huge page on x86-64 (and the alignment of a mapping).
#[cfg(target_os = "linux")]
const HUGE_PAGE: usize = 2 << 20;

/// A fixed-length array of plain items in a `Vec` or in a mapping of its own (see the module doc).
pub(super) struct HugeArray<T: Copy> {
    /// `len` initialised items at `ptr`, inside `storage` (kept apart so that reading the items
    /// never asks which storage holds them).
    ptr: NonNull<T>,
    len: usize,
    storage: Storage<T>,
}

enum Storage<T> {
    /// Owns the allocation that `ptr` points into; only dropped, never read.
    Heap { _items: Vec<T> },
    /// A private anonymous mapping of `bytes` from `ptr` on.
    #[cfg(target_os = "linux")]
    Mapped { bytes: usize },
}

// SAFETY: a `HugeArray` owns its items as a `Vec` would (the mapping is never shared or aliased).
unsafe impl<T: Copy + Send> Send for HugeArray<T> {}
// SAFETY: shared access only reads the items, as for a `Vec`.
unsafe impl<T: Copy + Sync> Sync for HugeArray<T> {}

impl<T: Copy> HugeArray<T> {
    /// The items of `items`, moved into a mapping of their own when they are large.
    pub(super) fn from_vec(items: Vec<T>) -> Self {
        match Self::map(items.len()) {
            Some((ptr, bytes)) => {
                // SAFETY: the mapping holds at least `items.len()` items and overlaps nothing.
                unsafe {
                    std::ptr::copy_nonoverlapping(items.as_ptr(), ptr.as_ptr(), items.len());
                }
                Self::mapped(ptr, items.len(), bytes)
            }
            None => Self::heap(items),
        }
    }

    fn heap(items: Vec<T>) -> Self {
        // A `Vec`'s pointer is non-null even when it is empty, and moving the `Vec` does not move
        // its items.
        HugeArray {
            ptr: NonNull::new(items.as_ptr() as *mut T).expect("a Vec's pointer is never null"),
            len: items.len(),
            storage: Storage::Heap { _items: items },
        }
    }

    /// `len` items, item `i` being `make(i)`, made on the rayon pool in runs of at least `min_len`.
    pub(super) fn from_fn_par(len: usize, min_len: usize, make: impl Fn(usize) -> T + Sync) -> Self
    where
        T: Send,
    {
        match Self::map(len) {
            Some((ptr, bytes)) => {
                // SAFETY: the mapping holds `len` (uninitialised) items, owned by no one else.
                let slots = unsafe {
                    std::slice::from_raw_parts_mut(ptr.as_ptr() as *mut MaybeUninit<T>, len)
                };
                let run = min_len.max(1);
                slots
                    .par_chunks_mut(run)
                    .enumerate()
                    .for_each(|(chunk, slots)| {
                        for (k, slot) in slots.iter_mut().enumerate() {
                            slot.write(make(chunk * run + k));
                        }
                    });
                Self::mapped(ptr, len, bytes)
            }
            None => {
                let mut items = Vec::with_capacity(len);
                (0..len)
                    .into_par_iter()
                    .with_min_len(min_len)
                    .map(&make)
                    .collect_into_vec(&mut items);
                Self::heap(items)
            }
        }
    }

    #[cfg(target_os = "linux")]
    fn mapped(ptr: NonNull<T>, len: usize, bytes: usize) -> Self {
        HugeArray {
            ptr,
            len,
            storage: Storage::Mapped { bytes },
        }
    }

    #[cfg(not(target_os = "linux"))]
    fn mapped(_: NonNull<T>, _: usize, _: usize) -> Self {
        unreachable!("nothing is mapped on this system")
    }

    /// A fresh mapping for `len` items, 2 MB aligned and advised onto huge pages, or `None` for a
    /// small array or when the system gives no mapping.
    #[cfg(target_os = "linux")]
    fn map(len: usize) -> Option<(NonNull<T>, usize)> {
        let wanted = len.checked_mul(std::mem::size_of::<T>())?;
        if wanted < MAPPED_MIN_BYTES || std::mem::align_of::<T>() > HUGE_PAGE {
            return None;
        }
        let bytes = wanted.checked_next_multiple_of(HUGE_PAGE)?;
        // Map one huge page more than needed, then trim to a 2 MB aligned run of `bytes`.
        let span = bytes.checked_add(HUGE_PAGE)?;
        // SAFETY: an anonymous private mapping at an address of the kernel's choosing touches no
        // existing memory; the result is checked below.
        let raw = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                span,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            )
        };
        if raw == libc::MAP_FAILED {
            return None;
        }
        let start = raw as usize;
        let aligned = start.next_multiple_of(HUGE_PAGE);
        let (head, tail) = (aligned - start, start + span - (aligned + bytes));
        // SAFETY: the head and the tail lie inside the mapping just made and outside the run kept;
        // `madvise` only changes how the run is backed. Failures leave a usable mapping.
        unsafe {
            if head > 0 {
                libc::munmap(raw, head);
            }
            if tail > 0 {
                libc::munmap((aligned + bytes) as *mut libc::c_void, tail);
            }
            libc::madvise(aligned as *mut libc::c_void, bytes, libc::MADV_HUGEPAGE);
        }
        Some((NonNull::new(aligned as *mut T)?, bytes))
    }

    #[cfg(not(target_os = "linux"))]
    fn map(_: usize) -> Option<(NonNull<T>, usize)> {
        None
    }
}

impl<T: Copy> Deref for HugeArray<T> {
    type Target = [T];

    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `len` initialised items live at `ptr` for as long as `self` (in its `Vec` or its
        // mapping), and nothing writes them.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Drop for HugeArray<T> {
    fn drop(&mut self) {
        #[cfg(target_os = "linux")]
        if let Storage::Mapped { bytes } = self.storage {
            let ptr = self.ptr;
            // SAFETY: the run was mapped by `map` with this length and is unmapped once; the items
            // are `Copy`, so there is nothing to drop.
            unsafe {
                libc::munmap(ptr.as_ptr() as *mut libc::c_void, bytes);
            }
        }
    }
}

impl<T: Copy> Clone for HugeArray<T> {
    fn clone(&self) -> Self {
        Self::from_vec(self.to_vec())
    }
}

impl<T: Copy + fmt::Debug> fmt::Debug for HugeArray<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&**self, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_and_large_arrays_hold_their_items() {
        for len in [0, 1, 1000, MAPPED_MIN_BYTES / 8 + 12_345] {
            let made = HugeArray::from_fn_par(len, 1024, |i| (i as u64) * 3 + 1);
            assert_eq!(made.len(), len);
            assert!(made.iter().enumerate().all(|(i, &x)| x == i as u64 * 3 + 1));
            let moved = HugeArray::from_vec(made.to_vec());
            assert_eq!(&*moved, &*made);
            let cloned = moved.clone();
            drop(moved);
            assert_eq!(&*cloned, &*made);
            assert_eq!(format!("{cloned:?}"), format!("{:?}", made.to_vec()));
        }
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn large_arrays_are_mapped_on_a_huge_page_boundary() {
        let made = HugeArray::from_vec(vec![7u32; MAPPED_MIN_BYTES / 4]);
        assert!(matches!(made.storage, Storage::Mapped { .. }));
        assert_eq!(made.as_ptr() as usize % HUGE_PAGE, 0);
        let small = HugeArray::from_vec(vec![7u32; 10]);
        assert!(matches!(small.storage, Storage::Heap { .. }));
    }
}
