//! Compiles and verifies every mission shipped under `missions/` when the CLI builds, so a
//! broken shipped mission fails `cargo build` (files named `*_as_printed.mcl` reproduce
//! published missions with their flaws and are expected to fail).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|x| x == "mcl") {
            out.push(p);
        }
    }
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions");
    println!("cargo::rerun-if-changed={}", root.display());
    println!("cargo::rerun-if-changed=../../catalog");
    let mut files = Vec::new();
    walk(&root, &mut files);
    files.sort();
    let catalog = match mcl::Catalog::builtin() {
        Ok(c) => c,
        Err(e) => {
            println!("cargo::error=the built-in catalog does not load: {e}");
            return;
        }
    };
    for f in files {
        println!("cargo::rerun-if-changed={}", f.display());
        let Ok(src) = std::fs::read_to_string(&f) else {
            println!("cargo::error=cannot read {}", f.display());
            continue;
        };
        let expected_to_fail = f
            .file_name()
            .is_some_and(|n| n.to_string_lossy().ends_with("_as_printed.mcl"));
        match (
            mcl::compile_source(&src, &catalog, &BTreeMap::new()),
            expected_to_fail,
        ) {
            (Ok(c), false) if c.net.certificate().is_proved() => {}
            (Ok(_), false) => {
                println!("cargo::error=shipped mission {} is not proved", f.display())
            }
            (Err(d), false) => {
                let text = mcl::render(&d, &f.display().to_string(), &src, false);
                println!(
                    "cargo::error=shipped mission {} does not compile",
                    f.display()
                );
                for line in text.lines() {
                    println!("cargo::error={line}");
                }
            }
            (Ok(_), true) => println!(
                "cargo::error={} reproduces a flawed mission and should fail to compile",
                f.display()
            ),
            (Err(_), true) => {}
        }
    }
}
