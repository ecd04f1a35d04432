//! The C ABI: the committed header is what cbindgen generates; the C example builds with the
//! system `cc`, runs on a recorded run and agrees with the Rust API; bad calls get codes and
//! messages; a cycle allocates nothing.

mod c_example;
mod contract;
mod header;
