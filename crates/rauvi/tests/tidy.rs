//! The workspace's own house rules, checked on the sources (issue #20, items 3 and 4): every
//! Rust file opens with its `//!` line saying what it is, ARCHITECTURE.md's code map names
//! every module of every crate (in that crate's section), and no crate root both makes a
//! module public and re-exports from it (one public path per type). Trybuild inputs (`tests/ui/`,
//! `tests/sealed/`) are compiler fixtures whose expected errors carry line numbers, and are
//! left out.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn crates() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .expect("crates/")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("Cargo.toml").exists())
        .collect();
    dirs.sort();
    dirs
}

/// The files that break a rule, for `files` and `check`.
fn offenders(files: &[PathBuf], check: impl Fn(&Path) -> bool) -> Vec<String> {
    files
        .iter()
        .filter(|f| !check(f))
        .map(|f| f.strip_prefix(root()).unwrap_or(f).display().to_string())
        .collect()
}

fn opens_with_doc(path: &Path) -> bool {
    std::fs::read_to_string(path).is_ok_and(|s| s.starts_with("//!"))
}

#[test]
fn every_rust_file_opens_with_what_it_is() {
    let mut files = Vec::new();
    for c in crates() {
        for sub in ["src", "tests", "benches", "examples", "build.rs"] {
            let p = c.join(sub);
            if p.is_file() {
                files.push(p);
            } else {
                rust_files(&p, &mut files);
            }
        }
    }
    files.retain(|f| {
        let s = f.to_string_lossy();
        !s.contains("/tests/ui/") && !s.contains("/tests/sealed/")
    });
    assert!(files.len() > 100, "found only {} files", files.len());
    let bad = offenders(&files, opens_with_doc);
    assert!(bad.is_empty(), "files without a `//!` first line: {bad:#?}");
}

/// The section of ARCHITECTURE.md about crate directory `dir` (`crates/aal`), up to the next.
fn section<'a>(architecture: &'a str, dir: &str) -> Option<&'a str> {
    let start = architecture.find(&format!("### `{dir}`"))?;
    let rest = &architecture[start + 4..];
    Some(&rest[..rest.find("\n### ").unwrap_or(rest.len())])
}

/// Whether `section` names module file `rel` (relative to `src/`): by its path, or, in a
/// module directory, by the directory (`export/`).
fn names(section: &str, rel: &Path) -> bool {
    let path = rel.to_string_lossy();
    let dir = rel
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .map(|d| format!("{}/", d.display()));
    section.contains(&*path) || dir.is_some_and(|d| section.contains(&d))
}

#[test]
fn the_code_map_names_every_module() {
    let architecture =
        std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let mut missing = Vec::new();
    for c in crates() {
        let dir = format!("crates/{}", c.file_name().expect("name").to_string_lossy());
        let Some(text) = section(&architecture, &dir) else {
            missing.push(format!("{dir}: no section"));
            continue;
        };
        let mut files = Vec::new();
        rust_files(&c.join("src"), &mut files);
        for f in files {
            let rel = f.strip_prefix(c.join("src")).expect("under src");
            let name = rel.file_name().expect("file").to_string_lossy();
            if name == "lib.rs" || name == "main.rs" {
                continue;
            }
            if !names(text, rel) {
                missing.push(format!("{dir}/src/{}", rel.display()));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "ARCHITECTURE.md's code map does not name: {missing:#?}"
    );
}

/// The modules of a crate root (`lib.rs` text) that are public *and* re-exported from: each
/// of their re-exported types would have two public paths.
fn doubled_modules(lib: &str) -> Vec<String> {
    lib.lines()
        .filter_map(|l| l.strip_prefix("pub mod ")?.strip_suffix(';'))
        .filter(|m| lib.contains(&format!("\npub use {m}::")))
        .map(str::to_owned)
        .collect()
}

#[test]
fn every_type_has_one_public_path() {
    let mut doubled = Vec::new();
    for c in crates() {
        let lib = c.join("src/lib.rs");
        let Ok(text) = std::fs::read_to_string(&lib) else {
            continue;
        };
        for m in doubled_modules(&text) {
            doubled.push(format!("{}: pub mod {m} and pub use {m}::…", lib.display()));
        }
    }
    assert!(doubled.is_empty(), "{doubled:#?}");
}

/// The checks catch what they check: a file without its line, a module nobody names, a
/// module public and re-exported from.
#[test]
fn the_checks_catch_a_missing_line_and_an_unnamed_module() {
    let dir = std::env::temp_dir().join(format!("rauvi-tidy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let (good, bad) = (dir.join("good.rs"), dir.join("bad.rs"));
    std::fs::write(&good, "//! A module.\nfn f() {}\n").expect("write");
    std::fs::write(&bad, "// not a doc line\nfn f() {}\n").expect("write");
    assert_eq!(
        offenders(&[good.clone(), bad.clone()], opens_with_doc).len(),
        1
    );
    let text = "### `crates/x`\n`link.rs`: the links; `export/` the formats.\n### `crates/y`\n";
    let s = section(text, "crates/x").expect("section");
    assert!(names(s, Path::new("link.rs")));
    assert!(names(s, Path::new("export/dot.rs")));
    assert!(!names(s, Path::new("executive.rs")));
    assert!(!section(text, "crates/y").is_some_and(|s| s.contains("link.rs")));
    let lib = "//! A crate.\npub mod net;\nmod builder;\npub mod player;\npub use net::Net;\npub use builder::NetBuilder;\n";
    assert_eq!(doubled_modules(lib), ["net"]);
    let _ = std::fs::remove_dir_all(&dir);
}
