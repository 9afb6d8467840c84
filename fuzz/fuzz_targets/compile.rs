//! Fuzzes the MCL lexer, parser, compiler (through the verified operators) and the
//! diagnostic renderer: no input may panic or hang.
#![no_main]

use std::collections::BTreeMap;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

fn catalog() -> Option<&'static mcl::Catalog> {
    static CATALOG: OnceLock<Option<mcl::Catalog>> = OnceLock::new();
    CATALOG.get_or_init(|| mcl::Catalog::builtin().ok()).as_ref()
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let Some(catalog) = catalog() else { return };
    match mcl::compile_source(&text, catalog, &BTreeMap::new()) {
        Ok(c) => {
            let _ = c.net.certificate.is_proved();
        }
        Err(d) => {
            let _ = mcl::render(&d, "fuzz.mcl", &text, false);
        }
    }
});
