//! `mission!`: compiles and verifies an MCL mission while Rust compiles, and embeds the
//! verified net in the binary. A mission that does not compile, or whose certificate has
//! findings, fails `cargo build` with the compiler's diagnostic.
//!
//! ```ignore
//! let m: mcl::Embedded = mcl_macros::mission!(file = "missions/object_recovery.mcl");
//! let inline = mcl_macros::mission!("mission { Goto(1, 2); Surface() }");
//! let (net, root) = m.net()?;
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

/// Compiles and verifies an MCL mission at build time; expands to an `mcl::Embedded`.
///
/// `mission!("mission { ... }")` takes the mission inline; `mission!(file = "path.mcl")`
/// reads it from a file relative to the invoking crate's manifest directory.
#[proc_macro]
pub fn mission(input: TokenStream) -> TokenStream {
    let toks: Vec<TokenTree> = input.into_iter().collect();
    let (src, name, span, path) = match toks.as_slice() {
        [TokenTree::Literal(l)] => match string_value(l) {
            Some(s) => (s, "inline mission".to_string(), l.span(), None),
            None => {
                return compile_error(
                    "mission!: expected a string literal with MCL, or file = \"path.mcl\"",
                    l.span(),
                );
            }
        },
        [
            TokenTree::Ident(id),
            TokenTree::Punct(p),
            TokenTree::Literal(l),
        ] if id.to_string() == "file" && p.as_char() == '=' => {
            let Some(rel) = string_value(l) else {
                return compile_error("mission!: file = expects a string literal", l.span());
            };
            let base = std::env::var("CARGO_MANIFEST_DIR")
                .map(PathBuf::from)
                .unwrap_or_default();
            let path = base.join(&rel);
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
        _ => {
            let span = toks
                .first()
                .map(TokenTree::span)
                .unwrap_or_else(Span::call_site);
            return compile_error(
                "mission!: expected a string literal with MCL, or file = \"path.mcl\"",
                span,
            );
        }
    };
    let catalog = match mcl::Catalog::builtin() {
        Ok(c) => c,
        Err(e) => return compile_error(&e.to_string(), span),
    };
    let compiled = match mcl::compile_source(&src, &catalog, &BTreeMap::new()) {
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
    // Rebuild when the mission file changes.
    let track = path
        .map(|p| {
            format!(
                "const _: &[u8] = include_bytes!({:?});",
                p.display().to_string()
            )
        })
        .unwrap_or_default();
    let code = format!(
        "{{ {track} ::mcl::Embedded {{ name: {name:?}, json: {json:?}, tasks: {tasks}, structures: {structures}, unbound: &[{unbound}] }} }}",
        tasks = compiled.net.certificate().tasks(),
        structures = compiled.net.certificate().structures(),
        unbound = unbound.join(", ")
    );
    code.parse()
        .unwrap_or_else(|_| compile_error("mission!: internal error generating code", span))
}
