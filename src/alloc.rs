//! A global allocator that asks Linux for transparent huge pages (2 MiB) on
//! large blocks.
//!
//! Why: a sphinx-sized weathering run holds about 6 GB in a few dozen large
//! arrays (the lattice's links, the state's pools), and each step reads them
//! at scattered places: a voxel's links, its neighbours' pressures and
//! concentrations across the slab and in the halo. With the 4 KiB pages of
//! this machine's default (`/sys/kernel/mm/transparent_hugepage/enabled` is
//! `madvise`), a wet step's reads touch far more pages than the TLB holds,
//! and many of them wait for a page walk. Blocks of [`THRESHOLD`] bytes or
//! more are therefore marked `MADV_HUGEPAGE` when they are allocated, before
//! they are touched, so the kernel backs them with 2 MiB pages where it can.
//!
//! It changes where memory comes from, never what it holds: results are the
//! same bytes with it or without it. Elsewhere than Linux, and when
//! [`set_huge_pages`]`(false)` was called, it is the system allocator.
//! Only binaries install it (`#[global_allocator]`); the library does not.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

/// Blocks of this many bytes or more are advised (4 MiB: such a block holds
/// at least one whole aligned 2 MiB page).
pub const THRESHOLD: usize = 4 << 20;

static ENABLED: AtomicBool = AtomicBool::new(true);

/// Turns the advice on or off for blocks allocated from now on (for
/// comparing the two in one build).
pub fn set_huge_pages(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// The system allocator, with large blocks marked for huge pages.
pub struct HugePages;

#[cfg(target_os = "linux")]
fn advise(ptr: *mut u8, len: usize) {
    const HUGE: usize = 2 << 20;
    if ptr.is_null() || len < THRESHOLD || !ENABLED.load(Ordering::Relaxed) {
        return;
    }
    let start = (ptr as usize).div_ceil(HUGE) * HUGE;
    let end = (ptr as usize + len) / HUGE * HUGE;
    if end > start {
        // SAFETY: [start, end) lies inside the block just allocated; the
        // advice changes how its pages are backed, not their contents. A
        // failure (a kernel without THP) leaves ordinary pages: ignored.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise(_ptr: *mut u8, _len: usize) {}

// SAFETY: every call is forwarded to `System` with its own arguments; the
// advice only changes the backing of memory `System` has just returned.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A large block from the allocator holds what was written to it, and
    /// on Linux with THP in `madvise` or `always` mode its aligned pages are
    /// marked for huge pages (the `hg` flag of /proc/self/smaps).
    #[test]
    fn a_large_block_is_advised_and_holds_its_bytes() {
        let layout = Layout::from_size_align(16 << 20, 8).unwrap();
        let a = HugePages;
        // SAFETY: the layout is non-zero; the block is freed below.
        let p = unsafe { a.alloc_zeroed(layout) };
        assert!(!p.is_null());
        let block = unsafe { std::slice::from_raw_parts_mut(p, layout.size()) };
        assert!(block.iter().step_by(4096).all(|&b| b == 0));
        for (i, b) in block.iter_mut().enumerate().step_by(4096) {
            *b = (i / 4096) as u8;
        }
        assert!(block
            .iter()
            .enumerate()
            .step_by(4096)
            .all(|(i, &b)| b == (i / 4096) as u8));
        #[cfg(target_os = "linux")]
        {
            let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
                .unwrap_or_default();
            if thp.contains("[madvise]") || thp.contains("[always]") {
                let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap();
                // The advice splits the mapping: look at its first whole
                // 2 MiB page.
                let at = (p as usize).div_ceil(2 << 20) * (2 << 20);
                let mut found = false;
                let mut inside = false;
                for line in smaps.lines() {
                    if let Some((range, _)) = line.split_once(' ') {
                        if let Some((lo, hi)) = range.split_once('-') {
                            if let (Ok(lo), Ok(hi)) =
                                (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
                            {
                                inside = lo <= at && at < hi;
                                continue;
                            }
                        }
                    }
                    if inside && line.starts_with("VmFlags:") {
                        found = line.split_whitespace().any(|f| f == "hg");
                    }
                }
                assert!(found, "the block's mapping is not marked for huge pages");
            }
        }
        unsafe { a.dealloc(p, layout) };
    }
}
