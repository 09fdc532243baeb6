//! Link-only helper crate; see `build.rs`. Reference it (`use vkwave_shaderc_link as _;`)
//! so that rustc loads it and passes its native libraries to the linker.
