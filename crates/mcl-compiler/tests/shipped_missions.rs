//! Every mission shipped under `missions/` compiles and is proved by construction, except the
//! paper's figure as printed, which must fail with the brace diagnostic. A broken shipped
//! mission fails `cargo test`.

use std::collections::BTreeMap;
use std::path::Path;

use mcl::{Catalog, compile_source, render};

fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).expect("missions/ exists").flatten() {
        let p = e.path();
        if p.is_dir() {
            walk(&p, out);
        } else if p.extension().is_some_and(|x| x == "mcl") {
            out.push(p);
        }
    }
}

#[test]
fn shipped_missions_compile_and_are_proved() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../missions");
    let mut files = Vec::new();
    walk(&root, &mut files);
    files.sort();
    assert!(files.len() >= 3, "missions found: {files:?}");
    let cat = Catalog::builtin().expect("builtin catalog");
    for f in files {
        let src = std::fs::read_to_string(&f).expect("readable");
        let name = f.display().to_string();
        let r = compile_source(&src, &cat, &BTreeMap::new());
        if name.ends_with("fig5_as_printed.mcl") {
            let e = r.expect_err("the figure as printed has a misplaced brace");
            assert_eq!(e[0].code, "E0107");
            continue;
        }
        match r {
            Ok(c) => assert!(
                c.net.certificate().is_proved(),
                "{name}: certificate findings {:?}",
                c.net.certificate().findings()
            ),
            Err(d) => panic!(
                "{name} does not compile:\n{}",
                render(&d, &name, &src, false)
            ),
        }
    }
}
