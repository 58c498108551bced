//! The raw exports the page's JavaScript calls (no wasm-bindgen: a dozen lines of glue in the
//! page). Protocol: `buf_alloc(n)` reserves `n` bytes in the module's memory and returns their
//! address; the page writes the scenario TOML and the hash there (UTF-8) and calls
//! `tune(base_ptr, base_len, hash_ptr, hash_len)`, which frees both, returns the length of the
//! answer (JSON, UTF-8) and leaves it at `out_ptr()` until the next call.
//!
//! This is the one place of the crate that needs `unsafe`: the page hands over addresses in
//! linear memory. Every address comes from `buf_alloc` and is checked against the live
//! allocations before it is read, so a wrong pointer from the page reads nothing.
#![allow(unsafe_code)]

use std::cell::RefCell;

thread_local! {
    /// Buffers handed to the page, by address.
    static BUFFERS: RefCell<Vec<Vec<u8>>> = const { RefCell::new(Vec::new()) };
    /// The last answer.
    static OUT: RefCell<Vec<u8>> = const { RefCell::new(Vec::new()) };
}

/// Reserves a zeroed buffer of `len` bytes for the page to write into; returns its address.
#[no_mangle]
pub extern "C" fn buf_alloc(len: usize) -> *mut u8 {
    BUFFERS.with(|b| {
        let mut v = vec![0u8; len.max(1)];
        let p = v.as_mut_ptr();
        b.borrow_mut().push(v);
        p
    })
}

/// Takes the buffer at `ptr` (from [`buf_alloc`]) back, or nothing for an unknown address.
fn take(ptr: *const u8, len: usize) -> Option<Vec<u8>> {
    BUFFERS.with(|b| {
        let mut b = b.borrow_mut();
        let i = b.iter().position(|v| v.as_ptr() == ptr)?;
        let mut v = b.swap_remove(i);
        v.truncate(len);
        Some(v)
    })
}

/// Runs [`crate::tune`] on the two buffers (freed here) and returns the answer's length.
#[no_mangle]
pub extern "C" fn tune(
    base_ptr: *const u8,
    base_len: usize,
    hash_ptr: *const u8,
    hash_len: usize,
) -> usize {
    let base = take(base_ptr, base_len).unwrap_or_default();
    let hash = take(hash_ptr, hash_len).unwrap_or_default();
    let answer = crate::tune(
        &String::from_utf8_lossy(&base),
        &String::from_utf8_lossy(&hash),
    );
    OUT.with(|o| {
        let mut o = o.borrow_mut();
        *o = answer.into_bytes();
        o.len()
    })
}

/// The address of the last answer.
#[no_mangle]
pub extern "C" fn out_ptr() -> *const u8 {
    OUT.with(|o| o.borrow().as_ptr())
}
