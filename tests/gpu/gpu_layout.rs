//! The shader and its Rust structs agree: naga parses and validates the shader as compiled (the
//! host's generated prelude and `shaders/engine.wgsl`) for every chamber count the tests use,
//! every struct that crosses to the GPU has the same size and field offsets on both sides
//! (WGSL's layout rules equal `repr(C)` for the generated members), the structure-of-arrays
//! accessors move every word the kernel uses exactly once, and the shared constants and structs
//! have the host's values and are declared in the prelude only.

use std::mem::size_of;

use fre::gpu::engine::{engine_source, ENGINE_WGSL};
use fre::gpu::layout::{
    from_soa, to_soa, wgsl_prelude, words_of, GpuAccum, GpuDispatch, GpuLater, GpuParams, GpuState,
    GpuStruct, SplitSum, SHARED_CONSTANTS,
};
use fre::gpu::WORKGROUP_SIZE;
use fre::model::accumulators::{Kind, ACCUMULATORS};
use fre::model::coefficients::COEFFICIENT_NAMES;
use fre::model::params::MAX_CHAMBERS;

/// The kernel of `n` chambers with the default workgroup size, parsed and validated.
fn module_for(n: u32, workgroup_size: u32) -> naga::Module {
    let source = engine_source(n, workgroup_size);
    let module = naga::front::wgsl::parse_str(&source)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&source)));
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .unwrap_or_else(|e| panic!("engine.wgsl for {n} chambers does not validate: {e:?}"));
    module
}

/// The kernel of `MAX_CHAMBERS` chambers, whose private structs are the Rust structs word for
/// word.
fn module() -> naga::Module {
    module_for(MAX_CHAMBERS as u32, WORKGROUP_SIZE)
}

/// The prelude of the default kernel.
fn prelude() -> String {
    wgsl_prelude(MAX_CHAMBERS as u32, WORKGROUP_SIZE)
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
    assert!(prelude().contains(&declaration), "{name}");
    assert!(
        !ENGINE_WGSL.contains(&declaration),
        "engine.wgsl declares {name} itself: it must come from the prelude"
    );
}

#[test]
fn the_kernel_validates_for_one_six_and_32_chambers_and_each_workgroup_size() {
    for n in [1, 6, 32] {
        for w in [32, 64, 128, 256] {
            let m = module_for(n, w);
            assert_eq!(constant(&m, "N_CHAMBERS"), n);
            let main = m.entry_points.iter().find(|e| e.name == "main").unwrap();
            assert_eq!(main.workgroup_size, [w, 1, 1]);
        }
    }
}

/// The accessors of `S` for `n` chambers: each word the kernel uses once, the others (per-
/// chamber entries beyond n) not at all, and a structure of arrays round-trips.
fn assert_soa<S: GpuStruct>(n: u32, sample: S) {
    let words = words_of::<S>(n);
    let total = std::mem::size_of::<S>() / 4;
    let mut seen = vec![0; total];
    for w in &words {
        seen[w.index] += 1;
    }
    assert!(
        seen.iter().all(|&c| c <= 1),
        "{}: a word twice",
        S::WGSL_NAME
    );
    let per_chamber = words_of::<S>(MAX_CHAMBERS as u32).len() - words_of::<S>(0).len();
    assert_eq!(
        words.len(),
        words_of::<S>(0).len() + per_chamber / MAX_CHAMBERS * n as usize,
        "{}",
        S::WGSL_NAME
    );
    if n == MAX_CHAMBERS as u32 {
        assert_eq!(
            words.len(),
            total,
            "{}: a word no accessor moves",
            S::WGSL_NAME
        );
    }
    let soa = to_soa(&[sample, sample, sample]);
    for back in from_soa::<S>(&soa, 3) {
        assert_eq!(bytemuck::bytes_of(&back), bytemuck::bytes_of(&sample));
    }
    // Word w of instance i lies at w·count + i.
    let item: &[u32] = bytemuck::cast_slice(std::slice::from_ref(&sample));
    for (w, &x) in item.iter().enumerate() {
        assert_eq!(soa[w * 3 + 2], x);
    }
}

#[test]
fn the_structure_of_arrays_accessors_move_each_used_word_once() {
    let p = fre::model::Scenario::builtin_baseline(&[]).unwrap().params;
    let state = GpuState::initial(&p);
    for n in [0, 1, 6, 32] {
        assert_soa(n, GpuParams::new(&p));
        assert_soa(n, state);
        assert_soa(n, GpuAccum::initial(&state));
        assert_soa(n, GpuLater::initial(&[2000, 4000, 8000]));
    }
    // The generated loads read exactly those words.
    let prelude = wgsl_prelude(6, WORKGROUP_SIZE);
    for (name, buffer, words) in [
        ("state", "state_words", words_of::<GpuState>(6)),
        ("accum", "accum_words", words_of::<GpuAccum>(6)),
        ("later", "later_words", words_of::<GpuLater>(6)),
    ] {
        let load = &prelude[prelude.find(&format!("fn load_{name}")).unwrap()..];
        let load = &load[..load.find("\n}\n").unwrap()];
        assert_eq!(
            load.matches(&format!("{buffer}[")).count(),
            words.len(),
            "{name}"
        );
        for w in &words {
            assert!(
                load.contains(&format!("v{} = ", w.path))
                    && load.contains(&format!(
                        "{buffer}[{}u * dispatch.instance_count + i]",
                        w.index
                    )),
                "{name}: {w:?}"
            );
        }
    }
}

#[test]
fn shader_validates_and_its_structs_match_the_rust_structs() {
    let m = module();
    assert_struct::<GpuParams>(&m);
    assert_struct::<GpuState>(&m);
    assert_struct::<SplitSum>(&m);
    assert_struct::<GpuAccum>(&m);
    assert_struct::<GpuDispatch>(&m);
    assert_struct::<GpuLater>(&m);
}

#[test]
fn params_hold_every_coefficient_and_accum_every_row_of_the_table() {
    let params: Vec<String> = GpuParams::fields().into_iter().map(|f| f.name).collect();
    assert_eq!(&params[..COEFFICIENT_NAMES.len()], COEFFICIENT_NAMES);
    let accum: Vec<String> = GpuAccum::fields().into_iter().map(|f| f.name).collect();
    let rows: Vec<&str> = ACCUMULATORS.iter().map(|r| r.name).collect();
    assert_eq!(accum, rows);
    // The fold moves every sum row, and only those.
    let prelude = prelude();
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
        assert!(prelude().contains(&declaration), "{name}");
        assert!(
            !ENGINE_WGSL.contains(&declaration),
            "engine.wgsl declares {name} itself: it must come from the prelude"
        );
    }
    // The per-chamber arrays are sized by the kernel's constant, in the shader and in the
    // generated structs.
    assert!(!ENGINE_WGSL.contains("array<f32, 32>"));
    assert!(!ENGINE_WGSL.contains("MAX_CHAMBERS>"));
    assert!(!wgsl_prelude(6, WORKGROUP_SIZE).contains(", 32>"));
}
