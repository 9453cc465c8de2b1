//! Arrays in memory backed by huge pages where the system allows it: on Linux, 2 MiB-aligned
//! allocations advised with `madvise(MADV_HUGEPAGE)` before they are touched, as Embree does
//! for its BVHs. Traversal reads a few cache lines at random places of tens of megabytes on
//! big meshes, and with 4 KiB pages nearly every one of them also misses the TLB
//! (1.2-million-triangle blob, trace_speed, one thread, best of 3, Mrays/s primary /
//! secondary / shadow: 2.26 / 2.05 / 4.67 → 2.43 / 2.37 / 5.08).

use skeltrace_memory::HUGE_PAGE;
use std::alloc::{self, Layout};
use std::ops::Deref;
use std::ptr::NonNull;

/// Arrays shorter than this stay on ordinary pages: a huge page would be mostly empty.
const MIN_HUGE_BYTES: usize = HUGE_PAGE;

/// A fixed-length array of `T`, on huge pages if it is big enough.
pub(crate) struct HugeArray<T: Copy> {
    ptr: NonNull<T>,
    len: usize,
    layout: Layout,
}

// SAFETY: the array owns its elements (like a `Box<[T]>`), which are `Send`/`Sync` if `T` is.
unsafe impl<T: Copy + Send> Send for HugeArray<T> {}
// SAFETY: as above; shared access only reads.
unsafe impl<T: Copy + Sync> Sync for HugeArray<T> {}

impl<T: Copy> HugeArray<T> {
    /// A copy of `items`.
    pub fn from_slice(items: &[T]) -> Self {
        Self::from_fn(items.len(), |i| items[i])
    }

    /// The array of `f(0)`, ..., `f(len - 1)`, written in place.
    pub fn from_fn(len: usize, mut f: impl FnMut(usize) -> T) -> Self {
        let bytes = std::mem::size_of::<T>()
            .checked_mul(len)
            .expect("array too large");
        let align = if bytes >= MIN_HUGE_BYTES {
            HUGE_PAGE
        } else {
            std::mem::align_of::<T>()
        };
        // Never zero-sized, so that `alloc` is defined.
        let size = bytes.next_multiple_of(align).max(align);
        let layout = Layout::from_size_align(size, align).expect("array too large");
        // SAFETY: `layout` has a non-zero size.
        let raw = unsafe { alloc::alloc(layout) };
        let Some(ptr) = NonNull::new(raw.cast::<T>()) else {
            alloc::handle_alloc_error(layout)
        };
        if align == HUGE_PAGE {
            skeltrace_memory::advise_huge_pages(raw, size);
        }
        // Freed as a whole if `f` panics part way (`T: Copy` needs no drop).
        let mut array = Self {
            ptr,
            len: 0,
            layout,
        };
        for i in 0..len {
            // SAFETY: the allocation holds `len` aligned values of `T`; `i < len`.
            unsafe { ptr.as_ptr().add(i).write(f(i)) };
        }
        array.len = len;
        array
    }
}

impl<T: Copy> Deref for HugeArray<T> {
    type Target = [T];

    #[inline(always)]
    fn deref(&self) -> &[T] {
        // SAFETY: `ptr` holds `len` initialized values for the array's life.
        unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
    }
}

impl<T: Copy> Drop for HugeArray<T> {
    fn drop(&mut self) {
        // SAFETY: allocated in `from_slice` with this layout.
        unsafe { alloc::dealloc(self.ptr.as_ptr().cast(), self.layout) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20))]

        /// The array holds the slice's values (or the function's), aligned, for small and
        /// huge-page sizes.
        #[test]
        fn arrays_copy_their_slice(len in prop_oneof![0usize..100, 300_000usize..700_000], seed in any::<u64>()) {
            let items: Vec<u64> = (0..len as u64).map(|i| i.wrapping_mul(seed | 1) ^ seed).collect();
            let array = HugeArray::from_slice(&items);
            prop_assert_eq!(&array[..], &items[..]);
            prop_assert_eq!(&HugeArray::from_fn(len, |i| items[i])[..], &items[..]);
            prop_assert_eq!(array.as_ptr() as usize % std::mem::align_of::<u64>(), 0);
            if len * 8 >= MIN_HUGE_BYTES {
                prop_assert_eq!(array.as_ptr() as usize % HUGE_PAGE, 0);
            }
        }
    }
}
