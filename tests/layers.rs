//! The architecture's invariants that a file can show: every crate depends only on crates in
//! lower layers (ARCHITECTURE.md), and no subcommand module imports another.

use std::collections::BTreeMap;
use std::path::Path;

/// The layer of each library crate (ARCHITECTURE.md).
const LAYERS: [(&str, u32); 13] = [
    ("skidpad-core", 0),
    ("skidpad-report", 0),
    ("skidpad-tyre", 1),
    ("skidpad-cont", 1),
    ("skidpad-sim", 1),
    ("skidpad-mcs", 1),
    ("skidpad-vehicle", 2),
    ("skidpad-analysis", 3),
    ("skidpad-steer", 3),
    ("skidpad-study", 4),
    ("skidpad-output", 5),
    ("skidpad-paper", 6),
    ("skidpad-serve", 6),
];

fn skidpad_deps(manifest: &Path, section: &str) -> Vec<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    doc.get(section)
        .and_then(|d| d.as_table())
        .map(|t| {
            t.keys()
                .filter(|k| k.starts_with("skidpad-"))
                .cloned()
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn every_crate_depends_only_on_lower_layers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let layer: BTreeMap<&str, u32> = LAYERS.into_iter().collect();
    let mut seen = 0;
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let manifest = entry.unwrap().path().join("Cargo.toml");
        let text = std::fs::read_to_string(&manifest).unwrap();
        let doc: toml::Table = text.parse().unwrap();
        let name = doc["package"]["name"].as_str().unwrap().to_string();
        let own = *layer
            .get(name.as_str())
            .unwrap_or_else(|| panic!("{name} has no layer in ARCHITECTURE.md / this test"));
        for dep in skidpad_deps(&manifest, "dependencies") {
            let l = layer[dep.as_str()];
            assert!(l < own, "{name} (layer {own}) depends on {dep} (layer {l})");
        }
        seen += 1;
    }
    assert_eq!(seen, LAYERS.len(), "every crate is in the table");
}

#[test]
fn no_subcommand_module_imports_another() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/cmd");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for (i, line) in text.lines().enumerate() {
            assert!(
                !line.contains("crate::cmd") && !line.contains("super::"),
                "{}:{}: a subcommand imports another module of src/cmd: {line}",
                path.display(),
                i + 1
            );
        }
    }
}
