//! Optional bearer-token authentication of the planner endpoints.
//!
//! Tokens come from a file (one per line; blank lines and `#` comments
//! skipped) and/or `GAITPLAN_AUTH_TOKENS` (comma separated). With none
//! configured every call is let through. With some, a call to `/v1/*`
//! (HTTP) or `gaitplan.v1.Planner` (gRPC) must carry
//! `Authorization: Bearer <token>`; one that does not is answered 401
//! `unauthorized` / UNAUTHENTICATED before its body is read, so it never
//! reaches the planner. Probes, the OpenAPI document, gRPC health and
//! reflection stay open; `/metrics` too unless `--auth-metrics`.
//!
//! The comparison is constant time: every presented token is padded to
//! [`MAX_TOKEN_LEN`] bytes and compared, with `subtle`, against every
//! configured token padded the same way, so the time taken depends on
//! neither the tokens' contents nor their lengths nor which one matched.

use axum::http::{header, HeaderMap};
use std::io;
use std::path::Path;
use subtle::{Choice, ConstantTimeEq};

/// The longest token accepted, in bytes (longer ones are refused at start).
pub const MAX_TOKEN_LEN: usize = 256;

/// A token padded to [`MAX_TOKEN_LEN`] bytes, with its true length.
struct Padded {
    bytes: [u8; MAX_TOKEN_LEN],
    len: u64,
}

impl Padded {
    fn new(token: &[u8]) -> Option<Padded> {
        if token.len() > MAX_TOKEN_LEN {
            return None;
        }
        let mut bytes = [0u8; MAX_TOKEN_LEN];
        bytes[..token.len()].copy_from_slice(token);
        Some(Padded {
            bytes,
            len: token.len() as u64,
        })
    }

    fn ct_eq(&self, other: &Padded) -> Choice {
        self.bytes.ct_eq(&other.bytes) & self.len.ct_eq(&other.len)
    }
}

/// The configured tokens; empty means authentication is off.
#[derive(Default)]
pub struct Tokens {
    tokens: Vec<Padded>,
}

impl std::fmt::Debug for Tokens {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Tokens({} configured)", self.tokens.len())
    }
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, message)
}

impl Tokens {
    /// The tokens of `file` (if given) and of `list` (comma separated, if
    /// given). A file that names no token, or a token that is too long or
    /// holds characters an HTTP header cannot carry, is an error: a server
    /// asked to authenticate never silently runs open.
    pub fn load(file: Option<&Path>, list: Option<&str>) -> io::Result<Tokens> {
        let mut raw: Vec<String> = Vec::new();
        if let Some(path) = file {
            let text = std::fs::read_to_string(path).map_err(|e| {
                io::Error::new(
                    e.kind(),
                    format!("cannot read the auth tokens file {}: {e}", path.display()),
                )
            })?;
            let before = raw.len();
            raw.extend(
                text.lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty() && !l.starts_with('#'))
                    .map(str::to_string),
            );
            if raw.len() == before {
                return Err(invalid(format!(
                    "the auth tokens file {} holds no token",
                    path.display()
                )));
            }
        }
        if let Some(list) = list {
            raw.extend(
                list.split(',')
                    .map(str::trim)
                    .filter(|t| !t.is_empty())
                    .map(str::to_string),
            );
        }
        let mut tokens = Vec::with_capacity(raw.len());
        for (i, t) in raw.iter().enumerate() {
            if !t.bytes().all(|b| b.is_ascii_graphic()) {
                return Err(invalid(format!(
                    "auth token {} holds a space or a non-printable or non-ASCII character",
                    i + 1
                )));
            }
            tokens.push(Padded::new(t.as_bytes()).ok_or_else(|| {
                invalid(format!(
                    "auth token {} is longer than {MAX_TOKEN_LEN} bytes",
                    i + 1
                ))
            })?);
        }
        Ok(Tokens { tokens })
    }

    pub fn enabled(&self) -> bool {
        !self.tokens.is_empty()
    }

    pub fn len(&self) -> usize {
        self.tokens.len()
    }

    /// Whether `presented` is one of the tokens, in constant time.
    pub fn accepts(&self, presented: &[u8]) -> bool {
        let Some(presented) = Padded::new(presented) else {
            return false;
        };
        let mut any = Choice::from(0);
        for t in &self.tokens {
            any |= t.ct_eq(&presented);
        }
        bool::from(any)
    }

    /// Whether the request's `Authorization: Bearer` header carries a
    /// token (always true when authentication is off).
    pub fn allows(&self, headers: &HeaderMap) -> bool {
        if !self.enabled() {
            return true;
        }
        let Some(value) = headers.get(header::AUTHORIZATION) else {
            return false;
        };
        let value = value.as_bytes();
        // The scheme is case-insensitive (RFC 9110 §11.1).
        match value.split_at_checked(7) {
            Some((scheme, token)) if scheme.eq_ignore_ascii_case(b"bearer ") => {
                self.accepts(token.trim_ascii())
            }
            _ => false,
        }
    }
}

/// Whether an HTTP path needs a token.
pub(crate) fn http_protected(path: &str, metrics: bool) -> bool {
    path.starts_with("/v1/") || (metrics && path == "/metrics")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(list: &str) -> Tokens {
        Tokens::load(None, Some(list)).unwrap()
    }

    #[test]
    fn accepts_exactly_the_configured_tokens() {
        let t = tokens("alpha, beta-2 ,,");
        assert_eq!(t.len(), 2);
        assert!(t.accepts(b"alpha"));
        assert!(t.accepts(b"beta-2"));
        for wrong in [
            &b""[..],
            b"alph",
            b"alphaa",
            b"ALPHA",
            b"beta",
            &[b'a'; 300],
        ] {
            assert!(!t.accepts(wrong), "{wrong:?}");
        }
        // Padding with zero bytes does not make a prefix match.
        assert!(!t.accepts(b"alpha\0"));
    }

    #[test]
    fn reads_the_bearer_header() {
        let t = tokens("s3cret");
        let with = |v: &str| {
            let mut h = HeaderMap::new();
            h.insert(header::AUTHORIZATION, v.parse().unwrap());
            t.allows(&h)
        };
        assert!(with("Bearer s3cret"));
        assert!(with("bearer s3cret"));
        assert!(!with("Bearer s3cre"));
        assert!(!with("Basic s3cret"));
        assert!(!with("s3cret"));
        assert!(!t.allows(&HeaderMap::new()));
        assert!(Tokens::default().allows(&HeaderMap::new()));
    }

    #[test]
    fn refuses_bad_configurations() {
        let dir = std::env::temp_dir().join(format!("gaitplan-auth-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let empty = dir.join("empty");
        std::fs::write(&empty, "# no tokens here\n\n").unwrap();
        assert!(Tokens::load(Some(&empty), None).is_err());
        let good = dir.join("good");
        std::fs::write(&good, "# ops\none\n  two  \n").unwrap();
        let t = Tokens::load(Some(&good), Some("three")).unwrap();
        assert_eq!(t.len(), 3);
        assert!(t.accepts(b"two") && t.accepts(b"three"));
        assert!(Tokens::load(Some(&dir.join("missing")), None).is_err());
        assert!(Tokens::load(None, Some(&"x".repeat(MAX_TOKEN_LEN + 1))).is_err());
        assert!(Tokens::load(None, Some("has space")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
