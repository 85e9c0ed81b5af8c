//! The module layers of docs/dev/architecture.md, enforced: every `crate::<module>` a file of `src/` names (outside
//! comments and its `#[cfg(test)]` module) belongs to a strictly lower layer than the file's own top-level module.
//! Test-only code may reach up; nothing else may, so the top-level modules form no cycle and the solver (`fe`)
//! knows no file format.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Layers from the bottom; a module may import only from layers below its own.
const LAYERS: &[&[&str]] = &[
    &["error", "spine"],
    &["fsio", "ccx", "stl", "inp", "linalg"],
    &["kinematics"],
    &["anatomy"],
    &["fe"],
    &["fe_adapter"],
    &["tissue"],
    &["msd", "msd_io"],
    &["translate", "output"],
    &["check"],
    &["commands"],
    &["sweep"],
];

/// Edges the layer order would allow but the design forbids: the solver knows no file format.
const FORBIDDEN: &[(&str, &str)] = &[("fe", "inp"), ("fe", "stl")];

/// What the crate root re-exports, by the module it comes from (`src/lib.rs`).
const ROOT_REEXPORTS: &[(&str, &str)] = &[("Error", "error"), ("Location", "error")];

fn layer_of(module: &str) -> Option<usize> {
    let module = ROOT_REEXPORTS.iter().find(|(n, _)| *n == module).map_or(module, |(_, m)| m);
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The `crate::<module>` names in the code of `text` (comments and the test module left out).
fn imports(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (no, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("#[cfg(test)]") {
            break;
        }
        if code.starts_with("//") {
            continue;
        }
        let code = code.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            let after = &rest[i + 7..];
            let name: String = after.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            rest = &after[name.len()..];
            if !name.is_empty() {
                out.push((no + 1, name));
            }
        }
    }
    out
}

/// The edges of `files` ((path, top-level module, text)) that break the layers, one message each.
fn violations(files: &[(String, String, String)]) -> Vec<String> {
    let mut wrong = Vec::new();
    for (path, module, text) in files {
        let Some(own) = layer_of(module) else {
            wrong.push(format!("{path}: module `{module}` is in no layer (add it to LAYERS and the doc)"));
            continue;
        };
        for (line, target) in imports(text) {
            if target == *module || ROOT_REEXPORTS.iter().any(|(n, m)| *n == target && m == module) {
                continue;
            }
            if FORBIDDEN.contains(&(module.as_str(), target.as_str())) {
                wrong.push(format!("{path}:{line}: `{module}` imports `{target}`, which the design forbids"));
                continue;
            }
            match layer_of(&target) {
                Some(l) if l < own => {}
                Some(_) => wrong.push(format!("{path}:{line}: `{module}` imports `{target}`, not below it")),
                None => wrong.push(format!("{path}:{line}: `{target}` is in no layer")),
            }
        }
    }
    wrong
}

#[test]
fn every_module_imports_only_from_layers_below_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    let mut files = Vec::new();
    let mut modules: BTreeMap<String, ()> = BTreeMap::new();
    for f in &paths {
        let rel = f.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().to_string();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" {
            continue;
        }
        modules.insert(module.clone(), ());
        files.push((format!("src/{}", rel.display()), module, std::fs::read_to_string(f).unwrap()));
    }
    let wrong = violations(&files);
    assert!(wrong.is_empty(), "layering broken:\n{}", wrong.join("\n"));
    // Every declared module exists, so the table cannot drift from the tree.
    for m in LAYERS.iter().flat_map(|l| l.iter()) {
        assert!(modules.contains_key(*m), "LAYERS names `{m}`, which src/ does not have");
    }
}

#[test]
fn a_back_edge_a_sideways_edge_and_an_unknown_module_are_caught() {
    let file = |path: &str, module: &str, text: &str| (path.to_string(), module.to_string(), text.to_string());
    let files = [
        file("src/fe/x.rs", "fe", "use crate::inp::Deck;\nuse crate::kinematics::Pose;\n"),
        file("src/msd/x.rs", "msd", "fn f() { crate::msd_io::read(); }\n"),
        file("src/new/x.rs", "new", "use crate::error::Error;\n"),
        // Comments and the test module may name anything.
        file("src/kinematics/x.rs", "kinematics", "// crate::anatomy\n#[cfg(test)]\nuse crate::anatomy::Unit;\n"),
    ];
    let wrong = violations(&files);
    assert_eq!(wrong.len(), 3, "{wrong:?}");
    assert!(wrong[0].starts_with("src/fe/x.rs:1: `fe` imports `inp`, which the design forbids"), "{}", wrong[0]);
    assert!(wrong[1].starts_with("src/msd/x.rs:1: `msd` imports `msd_io`"), "{}", wrong[1]);
    assert!(wrong[2].contains("module `new` is in no layer"), "{}", wrong[2]);
}

#[test]
fn the_layer_table_matches_the_architecture_page() {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/dev/architecture.md")).unwrap();
    for (k, layer) in LAYERS.iter().enumerate() {
        let row = format!("| {k} | {} |", layer.iter().map(|m| format!("`{m}`")).collect::<Vec<_>>().join(", "));
        assert!(doc.contains(&row), "docs/dev/architecture.md lacks the row `{row}`");
    }
}
