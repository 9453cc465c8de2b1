//! Memory hints shared by skeltrace's libraries: transparent huge pages for large arrays,
//! and cache prefetches.
//!
//! Both the collapse of a cubical complex (which reads several grids one plane apart) and
//! the traversal of a big scene's BVH (a few cache lines at random places of tens of
//! megabytes) wait on memory: with 4 KiB pages nearly every such read also misses the TLB,
//! and a read whose address is known early can be started early. Everything here is a hint:
//! it never changes what memory holds, and where the system or the CPU lacks the feature it
//! does nothing.

#![deny(missing_docs)]

/// The size of a huge page on x86_64 and most aarch64 Linux systems.
pub const HUGE_PAGE: usize = 2 << 20;

/// Asks the kernel to back the pages of `[ptr, ptr + len)` by huge pages on the first touch.
/// Linux's usual THP mode, `madvise`, gives huge pages only to memory that asks for them,
/// before it is touched. Ranges shorter than one huge page are left alone (they would gain
/// nothing), and a failure (THP disabled, an old kernel) leaves ordinary pages, which are
/// only slower. The range should lie inside an allocation of the caller's.
#[cfg(target_os = "linux")]
pub fn advise_huge_pages(ptr: *const u8, len: usize) {
    const PAGE: usize = 4096;
    if len < HUGE_PAGE {
        return;
    }
    // madvise wants a page-aligned start; allocators return pages plus a small header.
    let start = (ptr as usize).next_multiple_of(PAGE);
    let end = ptr as usize + len;
    if end > start {
        // SAFETY: MADV_HUGEPAGE changes no contents, only how future faults are served,
        // and the kernel checks that the range is mapped.
        unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) };
    }
}

/// Asks the kernel for huge pages (a no-op off Linux).
#[cfg(not(target_os = "linux"))]
pub fn advise_huge_pages(_ptr: *const u8, _len: usize) {}

/// Starts loading the cache line holding `ptr` into every cache level, so that a read a
/// little later does not wait for memory. Any address is allowed (a no-op off x86_64).
#[inline(always)]
pub fn prefetch<T>(ptr: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch never faults and has no visible effect, whatever the address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(ptr.cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = ptr;
}

/// [`prefetch`]es every 64-byte cache line of `item`.
#[inline(always)]
pub fn prefetch_lines<T>(item: &T) {
    let start = (item as *const T).cast::<u8>();
    for offset in (0..std::mem::size_of::<T>()).step_by(64) {
        prefetch(start.wrapping_add(offset));
    }
}
