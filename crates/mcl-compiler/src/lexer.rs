//! The MCL lexer: identifiers, numbers, strings, punctuation, keywords; `//` and `/* */`
//! comments are skipped. Bad characters become diagnostics and are skipped.

use petri::Span;

use crate::diag::Diagnostic;

/// A token kind.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// An identifier: a primitive name, a symbol such as `ON`, or a parameter.
    Ident(String),
    /// A number, possibly negative.
    Number(f64),
    /// A double-quoted string.
    Str(String),
    /// `{`
    LBrace,
    /// `}`
    RBrace,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `;`
    Semi,
    /// `,`
    Comma,
    /// A keyword.
    Kw(Kw),
    /// End of input.
    Eof,
}

/// Keywords.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Kw {
    /// `mission`
    Mission,
    /// `try`
    Try,
    /// `catch`
    Catch,
    /// `do`
    Do,
    /// `parallel`
    Parallel,
    /// `or`
    Or,
    /// `and`
    And,
    /// `if`
    If,
    /// `else`
    Else,
    /// `while`
    While,
}

impl Kw {
    /// The keyword as written.
    pub fn as_str(self) -> &'static str {
        match self {
            Kw::Mission => "mission",
            Kw::Try => "try",
            Kw::Catch => "catch",
            Kw::Do => "do",
            Kw::Parallel => "parallel",
            Kw::Or => "or",
            Kw::And => "and",
            Kw::If => "if",
            Kw::Else => "else",
            Kw::While => "while",
        }
    }
    fn from_str(s: &str) -> Option<Kw> {
        Some(match s {
            "mission" => Kw::Mission,
            "try" => Kw::Try,
            "catch" => Kw::Catch,
            "do" => Kw::Do,
            "parallel" => Kw::Parallel,
            "or" => Kw::Or,
            "and" => Kw::And,
            "if" => Kw::If,
            "else" => Kw::Else,
            "while" => Kw::While,
            _ => return None,
        })
    }
}

impl Tok {
    /// How the token is described in messages.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("identifier `{s}`"),
            Tok::Number(n) => format!("number `{n}`"),
            Tok::Str(_) => "a string".into(),
            Tok::LBrace => "`{`".into(),
            Tok::RBrace => "`}`".into(),
            Tok::LParen => "`(`".into(),
            Tok::RParen => "`)`".into(),
            Tok::Semi => "`;`".into(),
            Tok::Comma => "`,`".into(),
            Tok::Kw(k) => format!("`{}`", k.as_str()),
            Tok::Eof => "the end of the file".into(),
        }
    }
}

/// A token with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// What it is.
    pub tok: Tok,
    /// Where it is.
    pub span: Span,
}

fn sp(a: usize, b: usize) -> Span {
    Span {
        start: a as u32,
        end: b as u32,
    }
}

/// Splits `src` into tokens (always ending with `Eof`), reporting bad input.
pub fn lex(src: &str, diags: &mut Vec<Diagnostic>) -> Vec<Token> {
    let b = src.as_bytes();
    let mut i = 0;
    let mut out = Vec::new();
    while i < b.len() {
        let c = b[i];
        let start = i;
        match c {
            b' ' | b'\t' | b'\r' | b'\n' => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => match src[i + 2..].find("*/") {
                Some(k) => i = i + 2 + k + 2,
                None => {
                    diags.push(
                        Diagnostic::error(
                            "E0001",
                            "unterminated comment",
                            sp(i, i + 2),
                            "this `/*` is never closed",
                        )
                        .with_help("close the comment with `*/`"),
                    );
                    i = b.len();
                }
            },
            b'{' | b'}' | b'(' | b')' | b';' | b',' => {
                let tok = match c {
                    b'{' => Tok::LBrace,
                    b'}' => Tok::RBrace,
                    b'(' => Tok::LParen,
                    b')' => Tok::RParen,
                    b';' => Tok::Semi,
                    _ => Tok::Comma,
                };
                i += 1;
                out.push(Token {
                    tok,
                    span: sp(start, i),
                });
            }
            b'"' => {
                i += 1;
                let mut s = String::new();
                let mut closed = false;
                while i < b.len() {
                    match b[i] {
                        b'"' => {
                            closed = true;
                            i += 1;
                            break;
                        }
                        b'\\' if i + 1 < b.len() => {
                            let next = src[i + 1..].chars().next().unwrap_or('\\');
                            s.push(match next {
                                'n' => '\n',
                                't' => '\t',
                                other => other,
                            });
                            i += 1 + next.len_utf8();
                        }
                        b'\n' => break,
                        _ => {
                            let ch = src[i..].chars().next().unwrap_or('?');
                            s.push(ch);
                            i += ch.len_utf8();
                        }
                    }
                }
                if !closed {
                    diags.push(
                        Diagnostic::error(
                            "E0002",
                            "unterminated string",
                            sp(start, i),
                            "this string has no closing `\"`",
                        )
                        .with_help("strings end on the same line with `\"`"),
                    );
                }
                out.push(Token {
                    tok: Tok::Str(s),
                    span: sp(start, i),
                });
            }
            b'0'..=b'9' | b'-' | b'.' => {
                i += 1;
                while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                    i += 1;
                }
                if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
                    let save = i;
                    i += 1;
                    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
                        i += 1;
                    }
                    if i < b.len() && b[i].is_ascii_digit() {
                        while i < b.len() && b[i].is_ascii_digit() {
                            i += 1;
                        }
                    } else {
                        i = save;
                    }
                }
                // A number glued to letters (`12abc`) is one bad token, not two.
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let text = &src[start..i];
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => out.push(Token {
                        tok: Tok::Number(x),
                        span: sp(start, i),
                    }),
                    _ => {
                        let mut d = Diagnostic::error(
                            "E0003",
                            format!("`{text}` is not a number"),
                            sp(start, i),
                            "not a number",
                        );
                        if text.contains(',') || src[i..].starts_with(',') {
                            d = d.with_help("MCL numbers use `.` as decimal separator");
                        }
                        diags.push(d);
                        out.push(Token {
                            tok: Tok::Number(0.0),
                            span: sp(start, i),
                        });
                    }
                }
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let text = &src[start..i];
                let tok = match Kw::from_str(text) {
                    Some(k) => Tok::Kw(k),
                    None => Tok::Ident(text.to_string()),
                };
                out.push(Token {
                    tok,
                    span: sp(start, i),
                });
            }
            _ => {
                let ch = src[i..].chars().next().unwrap_or('?');
                i += ch.len_utf8();
                diags.push(Diagnostic::error(
                    "E0004",
                    format!("unexpected character `{ch}`"),
                    sp(start, i),
                    "not part of MCL",
                ));
            }
        }
    }
    out.push(Token {
        tok: Tok::Eof,
        span: sp(b.len(), b.len()),
    });
    out
}
