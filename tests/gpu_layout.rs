//! The shader and its Rust structs agree: naga parses and validates the shader as compiled (the
//! host's generated prelude and `shaders/engine.wgsl`), every struct that crosses to the GPU has
//! the same size and field offsets on both sides (WGSL's layout rules equal `repr(C)` for the
//! generated members), and the shared constants and structs have the host's values and are
//! declared in the prelude only.

use std::mem::size_of;

use fre::gpu::engine::{engine_source, ENGINE_WGSL};
use fre::gpu::layout::{
    wgsl_prelude, GpuAccum, GpuChunk, GpuParams, GpuState, GpuStruct, SplitSum, SHARED_CONSTANTS,
};
use fre::gpu::WORKGROUP_SIZE;
use fre::model::accumulators::{Kind, ACCUMULATORS};
use fre::model::coefficients::COEFFICIENT_NAMES;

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

/// The WGSL struct `S::WGSL_NAME` has the members, offsets and size of the Rust struct `S`.
fn assert_struct<S: GpuStruct>(module: &naga::Module) {
    let name = S::WGSL_NAME;
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("struct {name} not in the shader"))
        .1;
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|m| (m.name.as_deref().unwrap_or("?"), m.offset as usize))
        .collect();
    let fields = S::fields();
    let rust: Vec<(&str, usize)> = fields.iter().map(|f| (f.name.as_str(), f.offset)).collect();
    assert_eq!(
        wgsl, rust,
        "{name}: fields and offsets differ between WGSL and Rust"
    );
    assert_eq!(
        *span as usize,
        size_of::<S>(),
        "{name}: WGSL size {span} vs Rust size_of {}",
        size_of::<S>()
    );
    let declaration = format!("struct {name} {{");
    assert!(wgsl_prelude().contains(&declaration), "{name}");
    assert!(
        !ENGINE_WGSL.contains(&declaration),
        "engine.wgsl declares {name} itself: it must come from the prelude"
    );
}

#[test]
fn shader_validates_and_its_structs_match_the_rust_structs() {
    let m = module();
    assert_struct::<GpuParams>(&m);
    assert_struct::<GpuState>(&m);
    assert_struct::<SplitSum>(&m);
    assert_struct::<GpuAccum>(&m);
    assert_struct::<GpuChunk>(&m);
}

#[test]
fn params_hold_every_coefficient_and_accum_every_row_of_the_table() {
    let params: Vec<String> = GpuParams::fields().into_iter().map(|f| f.name).collect();
    assert_eq!(&params[..COEFFICIENT_NAMES.len()], COEFFICIENT_NAMES);
    let accum: Vec<String> = GpuAccum::fields().into_iter().map(|f| f.name).collect();
    let rows: Vec<&str> = ACCUMULATORS.iter().map(|r| r.name).collect();
    assert_eq!(accum, rows);
    // The fold moves every sum row, and only those.
    let prelude = wgsl_prelude();
    let fold = &prelude[prelude.find("fn fold_all").expect("fold_all")..];
    let fold = &fold[..fold.find("\n}\n").unwrap()];
    for row in ACCUMULATORS {
        let folded = fold.contains(&format!("(*a).{} = fold(", row.name))
            || fold.contains(&format!("(*a).{}[", row.name));
        assert_eq!(folded, row.kind.is_sum(), "{}", row.name);
    }
    assert!(ACCUMULATORS.iter().any(|r| r.kind == Kind::PerChamber));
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
