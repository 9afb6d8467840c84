//! Access tokens: the secret an operator's command must carry to reach an executive on another
//! host (the gateway checks it, issue #19), and the HMI's page access. Compared in constant
//! time; never printed.

/// A secret of at least [`AccessToken::MIN_LEN`] characters.
#[derive(Clone, PartialEq, Eq)]
pub struct AccessToken(String);

impl AccessToken {
    /// The shortest token accepted.
    pub const MIN_LEN: usize = 16;

    /// `text` (surrounding whitespace removed: a token file's newline is not part of it).
    pub fn new(text: &str) -> Result<Self, crate::Error> {
        let t = text.trim();
        if t.chars().count() < Self::MIN_LEN {
            return Err(crate::Error::WeakToken);
        }
        Ok(Self(t.to_owned()))
    }

    /// Whether `given` is this token (in time independent of where they differ).
    pub fn matches(&self, given: &[u8]) -> bool {
        same(self.0.as_bytes(), given)
    }

    /// The secret, for the one place that sends it.
    pub fn secret(&self) -> &str {
        &self.0
    }
}

impl std::fmt::Debug for AccessToken {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("AccessToken(…)")
    }
}

/// `a == b` in time that depends on their lengths only.
pub fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |d, (x, y)| d | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_is_long_enough_compared_whole_and_never_printed() {
        assert!(AccessToken::new("short").is_err());
        assert!(AccessToken::new("  fifteen chars  ").is_err());
        let t = AccessToken::new("0123456789abcdef\n").expect("16 characters");
        assert!(t.matches(b"0123456789abcdef"));
        assert!(!t.matches(b"0123456789abcdeF"));
        assert!(!t.matches(b"0123456789abcde"));
        assert!(!t.matches(b"0123456789abcdef0"));
        assert!(!format!("{t:?}").contains("0123"));
    }
}
