//! The program's memory allocator: the system's, with a clear message where an allocation
//! fails. `run` and `check` refuse a case whose memory estimate exceeds what the machine can
//! give (`case::memory`), but the estimate can be wrong and other programs can take the memory
//! meanwhile. Rust's default response to a failed allocation is an abort with a core dump; here
//! the program says how much it asked for, what to do about it, and exits with status 3, and a
//! run's last checkpoint stays as it was.
//!
//! Test-only switch: `SHEETFLOW_TEST_ALLOCATION_LIMIT=BYTES` refuses every single allocation
//! above BYTES, so that the tests can reach this path on any machine.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Exit status of a run stopped by a failed allocation.
pub const OUT_OF_MEMORY_STATUS: i32 = 3;

/// The system allocator with a message and a clean exit where it returns null.
pub struct Allocator;

/// The largest single allocation allowed (bytes): `usize::MAX` unless the test-only switch
/// sets it.
static LIMIT: AtomicUsize = AtomicUsize::new(usize::MAX);

/// Read the test-only switch; called once, first thing in `main`.
pub fn read_test_limit() {
    if let Some(limit) = std::env::var("SHEETFLOW_TEST_ALLOCATION_LIMIT")
        .ok()
        .and_then(|value| value.parse().ok())
    {
        LIMIT.store(limit, Ordering::Relaxed);
    }
}

// SAFETY: every call is passed to `System` unchanged, or refused by returning null (which
// `GlobalAlloc` allows), and the refusal path never returns to the caller.
unsafe impl GlobalAlloc for Allocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's layout contract is passed on unchanged.
        checked(layout.size(), || unsafe { System.alloc(layout) })
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as in `alloc`.
        checked(layout.size(), || unsafe { System.alloc_zeroed(layout) })
    }

    unsafe fn dealloc(&self, pointer: *mut u8, layout: Layout) {
        // SAFETY: `pointer` came from `System` with this layout.
        unsafe { System.dealloc(pointer, layout) }
    }

    unsafe fn realloc(&self, pointer: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as in `alloc`; `pointer` came from `System` with `layout`.
        checked(new_size, || unsafe {
            System.realloc(pointer, layout, new_size)
        })
    }
}

/// `allocate` a block of `bytes`, refused above the test-only limit; a null result ends the
/// program with the message of [`out_of_memory`].
fn checked(bytes: usize, allocate: impl FnOnce() -> *mut u8) -> *mut u8 {
    let pointer = if bytes > LIMIT.load(Ordering::Relaxed) {
        std::ptr::null_mut()
    } else {
        allocate()
    };
    if pointer.is_null() {
        out_of_memory(bytes);
    }
    pointer
}

/// Say that `bytes` could not be allocated and exit. Writes from a stack buffer, since the
/// heap has just failed.
fn out_of_memory(bytes: usize) -> ! {
    let mut message = [0u8; 512];
    let mut cursor = std::io::Cursor::new(&mut message[..]);
    let _ = writeln!(
        cursor,
        "error: out of memory: an allocation of {:.1} MiB failed. The case needs more memory \
         than this machine can give it now: `sheetflow check CASE` prints its estimate; use \
         fewer cells or grains, or a machine with more memory. A run keeps its last \
         checkpoint; continue it with --restart.",
        bytes as f64 / (1024.0 * 1024.0)
    );
    let written = cursor.position() as usize;
    let _ = std::io::stderr().write_all(&message[..written]);
    // SAFETY: `_exit` ends the process at once, without running atexit handlers that could
    // allocate.
    unsafe { libc::_exit(OUT_OF_MEMORY_STATUS) }
}
