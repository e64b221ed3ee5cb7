//! The shader and its Rust mirrors agree: naga parses and validates the shader as compiled (the
//! host's generated prelude and `shaders/engine.wgsl`), every struct that crosses to the GPU has
//! the same size and field offsets on both sides, and the shared constants have the host's
//! values and are declared in the prelude only.

use std::mem::size_of;

use fre::gpu::engine::{engine_source, ENGINE_WGSL};
use fre::gpu::layout::{
    wgsl_prelude, GpuAccum, GpuChunk, GpuParams, GpuState, SplitSum, SHARED_CONSTANTS,
};
use fre::gpu::WORKGROUP_SIZE;

fn module() -> naga::Module {
    let source = engine_source();
    let module = naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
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

/// The value naga sees for the module-scope constant `name`.
fn constant(m: &naga::Module, name: &str) -> u32 {
    let (_, c) = m
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("constant {name} not in the shader"));
    match m.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("{name}: not a u32 literal: {e:?}"),
    }
}

#[test]
fn the_shared_constants_have_the_host_s_values_and_live_in_the_prelude_only() {
    let m = module();
    assert!(SHARED_CONSTANTS.iter().any(|(n, _)| *n == "MAX_CHAMBERS"));
    for (name, value) in SHARED_CONSTANTS {
        assert_eq!(constant(&m, name), value, "{name}");
        let declaration = format!("const {name}:");
        assert!(wgsl_prelude().contains(&declaration), "{name}");
        assert!(
            !ENGINE_WGSL.contains(&declaration),
            "engine.wgsl declares {name} itself: it must come from the prelude"
        );
    }
    // The per-chamber arrays are sized by the constant.
    assert!(!ENGINE_WGSL.contains("array<f32, 32>"));
}
