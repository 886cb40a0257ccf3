//! The renderer: every shader validates with naga on the CPU, and offscreen images of the
//! default mission show what the cameras must see.

use std::path::Path;

use mason::render::scene::{COMMON_WGSL_FILE, SHADERS};

#[test]
fn every_shader_file_is_a_pipeline_and_validates() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shaders");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".wgsl"))
        .collect();
    on_disk.sort();
    let mut known: Vec<String> = SHADERS.iter().map(|(n, _)| n.to_string()).collect();
    known.push(COMMON_WGSL_FILE.to_string());
    known.sort();
    assert_eq!(on_disk, known, "shaders/ and the renderer's pipelines disagree");
    for (name, source) in SHADERS {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        let mut validator = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        );
        validator
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        let has = |stage: &str| module.entry_points.iter().any(|e| e.name == stage);
        assert!(has("fs_main"), "{name} has no fs_main");
        assert!(has("vs_main") || has("vs_instance"), "{name} has no vertex stage");
    }
}
