//! Large zeroed buffers, backed by transparent huge pages where the system offers them.
//!
//! The collapse reads the grid of a complex one plane apart (about 256 KiB at 256³ voxels)
//! and several such grids at once (X, W, the marks of L, the dates, D1 and Ω1). On 4 KiB
//! pages nearly every one of those reads also misses the TLB; with 2 MiB pages the whole
//! working set stays mapped. Linux's default THP mode is often `madvise`, which gives huge
//! pages only to memory that asks for them, before it is first touched.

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

/// Buffers smaller than one huge page gain nothing from the advice.
const HUGE_PAGE: usize = 2 << 20;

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
    advise_huge_pages(ptr, layout.size());
    // SAFETY: `ptr` comes from the global allocator with the layout of `[T; len]`, and
    // `len` zeroed elements are valid values of `T` (`Zeroable`).
    unsafe { Vec::from_raw_parts(ptr.cast::<T>(), len, len) }
}

/// Asks the kernel to back the pages of `[ptr, ptr + len)` by huge pages. Only advice: a
/// failure (THP disabled, an old kernel) leaves ordinary pages, which are just slower.
#[cfg(target_os = "linux")]
fn advise_huge_pages(ptr: *mut u8, len: usize) {
    const PAGE: usize = 4096;
    if len < HUGE_PAGE {
        return;
    }
    // madvise wants a page-aligned start; allocators return pages plus a small header.
    let start = (ptr as usize).next_multiple_of(PAGE);
    let end = ptr as usize + len;
    // SAFETY: the range lies inside an allocation we own; MADV_HUGEPAGE changes no
    // contents, only how future faults are served.
    unsafe {
        libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages(_ptr: *mut u8, _len: usize) {}

/// Starts loading the cache line holding `ptr` into every cache level, so that a read a
/// little later does not wait for memory. A hint only: any address is allowed.
#[inline(always)]
pub(crate) fn prefetch<T>(ptr: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch never faults and has no visible effect, whatever the address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(ptr.cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = ptr;
}

#[cfg(test)]
mod tests {
    use super::*;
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
