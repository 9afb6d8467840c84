//! `mission!`: compiles and verifies an MCL mission while Rust compiles, and embeds the
//! verified net in the binary. A mission that does not compile, or whose certificate has
//! findings, fails `cargo build` with the compiler's diagnostic.
//!
//! ```ignore
//! let m: mcl::Embedded = mcl_macros::mission!(file = "missions/object_recovery.mcl");
//! let inline = mcl_macros::mission!("mission { Goto(1, 2); Surface() }");
//! let own = mcl_macros::mission!(
//!     file = "missions/sonar.mcl",
//!     catalog = "catalog/sonar.toml",
//!     params = "missions/sonar.params.toml",
//! );
//! let (net, root) = m.net()?; // to inspect or export
//! let certified = own.certified()?; // to play: proved again, exhaustively
//! ```
//! Files are relative to the invoking crate's `CARGO_MANIFEST_DIR`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use proc_macro::{Delimiter, Group, Literal, Punct, Spacing, Span, TokenStream, TokenTree};

fn compile_error(msg: &str, span: Span) -> TokenStream {
    let mut ts: Vec<TokenTree> = vec![
        TokenTree::Punct(Punct::new(':', Spacing::Joint)),
        TokenTree::Punct(Punct::new(':', Spacing::Alone)),
        TokenTree::Ident(proc_macro::Ident::new("core", span)),
        TokenTree::Punct(Punct::new(':', Spacing::Joint)),
        TokenTree::Punct(Punct::new(':', Spacing::Alone)),
        TokenTree::Ident(proc_macro::Ident::new("compile_error", span)),
        TokenTree::Punct(Punct::new('!', Spacing::Alone)),
    ];
    let mut lit = Literal::string(msg);
    lit.set_span(span);
    let mut g = Group::new(
        Delimiter::Parenthesis,
        TokenStream::from(TokenTree::Literal(lit)),
    );
    g.set_span(span);
    ts.push(TokenTree::Group(g));
    for t in &mut ts {
        t.set_span(span);
    }
    ts.into_iter().collect()
}

/// The value of a string literal token (`"..."` or `r#"..."#`), or `None`.
fn string_value(lit: &Literal) -> Option<String> {
    let s = lit.to_string();
    if let Some(rest) = s.strip_prefix('r') {
        let hashes = rest.chars().take_while(|&c| c == '#').count();
        let inner = &rest[hashes..];
        return inner
            .strip_prefix('"')
            .and_then(|x| x.strip_suffix(&format!("\"{}", "#".repeat(hashes))))
            .map(str::to_string);
    }
    let inner = s.strip_prefix('"')?.strip_suffix('"')?;
    let mut out = String::new();
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next()? {
            'n' => out.push('\n'),
            't' => out.push('\t'),
            'r' => out.push('\r'),
            '0' => out.push('\0'),
            '\\' => out.push('\\'),
            '"' => out.push('"'),
            '\'' => out.push('\''),
            '\n' => {
                // Line continuation: skip leading whitespace of the next line.
                let rest: String = chars.clone().collect();
                let skip = rest.len() - rest.trim_start().len();
                for _ in 0..skip {
                    chars.next();
                }
            }
            _ => return None,
        }
    }
    Some(out)
}

/// The mission's source, its name, the span to report at, and the file it came from.
type Source = (String, String, Span, Option<PathBuf>);

/// A path relative to the invoking crate's manifest directory.
fn manifest_path(rel: &str) -> PathBuf {
    std::env::var("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_default()
        .join(rel)
}

/// `key = "value"` at the start of `toks`: the key, the value's literal, and how many tokens.
fn key_value(toks: &[TokenTree]) -> Option<(String, &Literal)> {
    match toks {
        [
            TokenTree::Ident(id),
            TokenTree::Punct(p),
            TokenTree::Literal(l),
            ..,
        ] if p.as_char() == '=' => Some((id.to_string(), l)),
        _ => None,
    }
}

const USAGE: &str = "mission!: expected a string literal with MCL, or file = \"path.mcl\", then \
                     optionally catalog = \"catalog.toml\" and params = \"params.toml\"";

/// Where `mcl` is for the invoking crate: `::mcl` (a dependency on `rauvi-mcl`, under any
/// name) or `::rauvi::mcl` (a dependency on the facade only).
fn mcl_path() -> String {
    use proc_macro_crate::{FoundCrate, crate_name};
    match crate_name("rauvi-mcl") {
        Ok(FoundCrate::Itself) => "crate".into(),
        Ok(FoundCrate::Name(n)) => format!("::{n}"),
        Err(_) => match crate_name("rauvi") {
            Ok(FoundCrate::Name(n)) => format!("::{n}::mcl"),
            _ => "::mcl".into(),
        },
    }
}

/// Compiles and verifies an MCL mission at build time; expands to an `mcl::Embedded`.
///
/// `mission!("mission { ... }")` takes the mission inline; `mission!(file = "path.mcl")`
/// reads it from a file relative to the invoking crate's manifest directory. Then, optional
/// and in any order: `catalog = "catalog.toml"` (merged over the built-in catalog, as
/// `rauvi-cli --catalog` does) and `params = "params.toml"` (the template parameters' values).
/// The expansion names `mcl` as the invoking crate depends on it (`rauvi-mcl` directly, or the
/// `rauvi` facade).
#[proc_macro]
pub fn mission(input: TokenStream) -> TokenStream {
    let toks: Vec<TokenTree> = input.into_iter().collect();
    let first_span = toks
        .first()
        .map(TokenTree::span)
        .unwrap_or_else(Span::call_site);
    // The items, split at top-level commas.
    let items: Vec<&[TokenTree]> = toks
        .split(|t| matches!(t, TokenTree::Punct(p) if p.as_char() == ','))
        .filter(|i| !i.is_empty())
        .collect();
    let Some((first, rest)) = items.split_first() else {
        return compile_error(USAGE, first_span);
    };
    let mut tracked: Vec<PathBuf> = Vec::new();
    let (src, name, span, path): Source = match first {
        [TokenTree::Literal(l)] => match string_value(l) {
            Some(s) => (s, "inline mission".to_string(), l.span(), None),
            None => return compile_error(USAGE, l.span()),
        },
        _ => match key_value(first) {
            Some((k, l)) if k == "file" && first.len() == 3 => {
                let Some(rel) = string_value(l) else {
                    return compile_error("mission!: file = expects a string literal", l.span());
                };
                let path = manifest_path(&rel);
                match std::fs::read_to_string(&path) {
                    Ok(s) => (s, rel, l.span(), Some(path)),
                    Err(e) => {
                        return compile_error(
                            &format!("mission!: cannot read {}: {e}", path.display()),
                            l.span(),
                        );
                    }
                }
            }
            _ => return compile_error(USAGE, first_span),
        },
    };
    tracked.extend(path);
    let mut catalog = match mcl::Catalog::builtin() {
        Ok(c) => c,
        Err(e) => return compile_error(&e.to_string(), span),
    };
    let mut params = BTreeMap::new();
    for item in rest {
        let Some((key, l)) = key_value(item).filter(|_| item.len() == 3) else {
            let span = item.first().map_or(span, TokenTree::span);
            return compile_error(USAGE, span);
        };
        if key != "catalog" && key != "params" {
            return compile_error(
                &format!("mission!: unknown argument `{key}` (catalog, params)"),
                item[0].span(),
            );
        }
        let Some(rel) = string_value(l) else {
            return compile_error(
                &format!("mission!: {key} = expects a string literal"),
                l.span(),
            );
        };
        let file = manifest_path(&rel);
        let text = match std::fs::read_to_string(&file) {
            Ok(t) => t,
            Err(e) => {
                return compile_error(
                    &format!("mission!: cannot read {}: {e}", file.display()),
                    l.span(),
                );
            }
        };
        match key.as_str() {
            "catalog" => {
                if let Err(e) = catalog.merge_toml(&text, &rel, file.parent()) {
                    return compile_error(&format!("mission!: {e}"), l.span());
                }
            }
            "params" => match mcl::params_from_toml(&text, &rel) {
                Ok(p) => params.extend(p),
                Err(e) => return compile_error(&format!("mission!: {e}"), l.span()),
            },
            _ => unreachable!("checked above"),
        }
        tracked.push(file);
    }
    let compiled = match mcl::compile_source(&src, &catalog, &params) {
        Ok(c) => c,
        Err(diags) => {
            let text = mcl::render(&diags, &name, &src, false);
            return compile_error(&format!("the MCL mission does not compile:\n{text}"), span);
        }
    };
    if !compiled.net.certificate().is_proved() {
        return compile_error(
            &format!(
                "the MCL mission is not proved: {:?}",
                compiled.net.certificate().findings()
            ),
            span,
        );
    }
    let json = petri::export::to_json(compiled.net.net(), &compiled.net.interface());
    let unbound: Vec<String> = compiled
        .unbound()
        .iter()
        .map(|s| format!("{s:?}"))
        .collect();
    // Rebuild when the mission, catalog or parameter file changes.
    let track: String = tracked
        .iter()
        .map(|p| {
            format!(
                "const _: &[u8] = include_bytes!({:?});",
                p.display().to_string()
            )
        })
        .collect();
    let code = format!(
        "{{ {track} {mcl}::Embedded {{ name: {name:?}, json: {json:?}, tasks: {tasks}, structures: {structures}, unbound: &[{unbound}] }} }}",
        mcl = mcl_path(),
        tasks = compiled.net.certificate().tasks(),
        structures = compiled.net.certificate().structures(),
        unbound = unbound.join(", ")
    );
    code.parse()
        .unwrap_or_else(|_| compile_error("mission!: internal error generating code", span))
}
