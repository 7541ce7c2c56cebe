//! Exports an ordinary C function and nothing else.

/// Adds two numbers.
#[no_mangle]
pub extern "C" fn add(a: i32, b: i32) -> i32 {
    a + b
}
