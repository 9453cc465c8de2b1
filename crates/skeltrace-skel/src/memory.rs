//! Large zeroed buffers, backed by transparent huge pages where the system offers them.
//!
//! The collapse reads the grid of a complex one plane apart (about 256 KiB at 256³ voxels)
//! and several such grids at once (X, W, the marks of L, the dates, D1 and Ω1). On 4 KiB
//! pages nearly every one of those reads also misses the TLB; with 2 MiB pages the whole
//! working set stays mapped. Linux's default THP mode is often `madvise`, which gives huge
//! pages only to memory that asks for them, before it is first touched.

pub(crate) use skeltrace_memory::prefetch;
use std::alloc::{alloc_zeroed, handle_alloc_error, Layout};
use std::sync::atomic::{AtomicU16, AtomicU8};

/// Types whose all-zero bit pattern is a valid value.
///
/// # Safety
/// Implement only for such types: [`zeroed_vec`] hands out zeroed memory as values of them.
pub(crate) unsafe trait Zeroable {}

// SAFETY: integers and atomic integers are valid when all bits are zero.
unsafe impl Zeroable for u16 {}
unsafe impl Zeroable for u32 {}
unsafe impl Zeroable for AtomicU8 {}
unsafe impl Zeroable for AtomicU16 {}

/// A vector of `len` zeroed elements, advised to live on huge pages when large.
pub(crate) fn zeroed_vec<T: Zeroable>(len: usize) -> Vec<T> {
    let layout = Layout::array::<T>(len).expect("buffer size overflows");
    if layout.size() == 0 {
        return Vec::new();
    }
    // SAFETY: the layout has a non-zero size.
    let ptr = unsafe { alloc_zeroed(layout) };
    if ptr.is_null() {
        handle_alloc_error(layout);
    }
    skeltrace_memory::advise_huge_pages(ptr, layout.size());
    // SAFETY: `ptr` comes from the global allocator with the layout of `[T; len]`, and
    // `len` zeroed elements are valid values of `T` (`Zeroable`).
    unsafe { Vec::from_raw_parts(ptr.cast::<T>(), len, len) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeltrace_memory::HUGE_PAGE;
    use std::sync::atomic::Ordering::Relaxed;

    #[test]
    fn buffers_are_zeroed_and_writable_at_every_size() {
        for len in [0, 1, 4095, HUGE_PAGE + 17, 3 * HUGE_PAGE] {
            let v: Vec<AtomicU8> = zeroed_vec(len);
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|b| b.load(Relaxed) == 0));
            if let Some(last) = v.last() {
                last.store(7, Relaxed);
                assert_eq!(v[len - 1].load(Relaxed), 7);
            }
            let w: Vec<u16> = zeroed_vec(len / 2);
            assert!(w.iter().all(|&x| x == 0));
        }
    }
}
