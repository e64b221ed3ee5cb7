//! The shader and its Rust mirrors agree: naga parses and validates `shaders/engine.wgsl`, and
//! every struct that crosses to the GPU has the same size and field offsets on both sides.

use std::mem::size_of;

use fre::gpu::engine::ENGINE_WGSL;
use fre::gpu::layout::{GpuAccum, GpuChunk, GpuParams, GpuState, SplitSum};
use fre::gpu::WORKGROUP_SIZE;

fn module() -> naga::Module {
    let module = naga::front::wgsl::parse_str(ENGINE_WGSL)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(ENGINE_WGSL)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("engine.wgsl does not validate: {e:?}"));
    module
}

fn assert_struct(
    module: &naga::Module,
    name: &str,
    rust_size: usize,
    rust_fields: &[(&str, usize)],
) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in engine.wgsl"))
        .1;
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize))
        .collect();
    assert_eq!(
        wgsl, rust_fields,
        "{name}: fields and offsets differ between WGSL and Rust"
    );
    assert_eq!(
        *span as usize, rust_size,
        "{name}: WGSL size {span} vs Rust size_of {rust_size}"
    );
}

#[test]
fn shader_validates_and_its_structs_match_the_rust_mirrors() {
    let m = module();
    assert_struct(
        &m,
        "Params",
        size_of::<GpuParams>(),
        GpuParams::FIELD_OFFSETS,
    );
    assert_struct(&m, "State", size_of::<GpuState>(), GpuState::FIELD_OFFSETS);
    assert_struct(
        &m,
        "SplitSum",
        size_of::<SplitSum>(),
        SplitSum::FIELD_OFFSETS,
    );
    assert_struct(&m, "Accum", size_of::<GpuAccum>(), GpuAccum::FIELD_OFFSETS);
    assert_struct(&m, "Chunk", size_of::<GpuChunk>(), GpuChunk::FIELD_OFFSETS);
}

#[test]
fn workgroup_size_is_the_one_the_host_dispatches_with() {
    let m = module();
    let main = m
        .entry_points
        .iter()
        .find(|e| e.name == "main")
        .expect("entry point main");
    assert_eq!(main.workgroup_size, [WORKGROUP_SIZE, 1, 1]);
}
