//! Who may trigger the station by mail (gcs.md §3 "a message triggers when its sender is on
//! the allow-list").
//!
//! A From header is trivially forged, so two optional checks can be added: a shared `secret`
//! that must appear in the subject or body, and trust in the `Authentication-Results` header
//! (RFC 8601) that the receiving mail server writes: with `trust_auth_results = "mx.example"`
//! a message needs a `mx.example; dmarc=pass` result whose `header.from` (when given) is the
//! sender's domain. The server must strip such headers arriving from outside (RFC 8601 §5),
//! which every mainstream server does for its own authserv-id.
//!
//! Every refusal means: no trigger and no reply (a reply to a forged sender is backscatter).
//! Pure code (no I/O), built by the fuzz crate by path.

use super::parse::Inbound;

/// What a message must satisfy.
#[derive(Debug, Clone, Copy)]
pub struct Policy<'a> {
    /// Exact addresses or `@domain`, case-insensitive.
    pub allow_from: &'a [String],
    /// Must appear in subject or body when not empty.
    pub secret: &'a str,
    /// authserv-id whose `dmarc=pass` is required when not empty.
    pub trust_auth_results: &'a str,
}

/// Why a message may not trigger.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// No usable From address.
    NoSender,
    /// The sender is not on the allow-list.
    NotAllowed(String),
    /// The secret is missing.
    NoSecret(String),
    /// No trusted `dmarc=pass` for the sender's domain.
    NoDmarcPass(String),
}

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Refusal::NoSender => write!(f, "no From address"),
            Refusal::NotAllowed(s) => write!(f, "sender {s} is not in mail.allow_from"),
            Refusal::NoSecret(s) => write!(f, "mail from {s} does not carry the secret"),
            Refusal::NoDmarcPass(s) => {
                write!(f, "mail from {s} has no trusted dmarc=pass result")
            }
        }
    }
}

/// The sender's address when `msg` may trigger, else why not.
pub fn authorise(msg: &Inbound, policy: &Policy<'_>) -> Result<String, Refusal> {
    let from = msg.from.clone().ok_or(Refusal::NoSender)?;
    if !allowed(&from, policy.allow_from) {
        return Err(Refusal::NotAllowed(from));
    }
    if !policy.secret.is_empty()
        && !msg.subject.contains(policy.secret)
        && !msg.text.contains(policy.secret)
    {
        return Err(Refusal::NoSecret(from));
    }
    if !policy.trust_auth_results.is_empty()
        && !msg
            .auth_results
            .iter()
            .any(|h| dmarc_pass(h, policy.trust_auth_results, &from))
    {
        return Err(Refusal::NoDmarcPass(from));
    }
    Ok(from)
}

/// Whether `from` matches an entry: the whole address, or its domain for `@domain`.
pub fn allowed(from: &str, allow: &[String]) -> bool {
    let from = from.trim().to_ascii_lowercase();
    let Some((_, domain)) = from.rsplit_once('@') else {
        return false;
    };
    allow.iter().any(|entry| {
        let e = entry.trim().to_ascii_lowercase();
        match e.strip_prefix('@') {
            Some(d) => d == domain,
            None => e == from,
        }
    })
}

/// Whether one `Authentication-Results` value is from `authserv` and says `dmarc=pass` for
/// the domain of `from` (RFC 8601 §2.2: `authserv-id [version]; method=result props; ...`).
pub fn dmarc_pass(header: &str, authserv: &str, from: &str) -> bool {
    let mut fields = header.split(';');
    let id = fields
        .next()
        .and_then(|f| f.split_whitespace().next())
        .unwrap_or("");
    if !id.eq_ignore_ascii_case(authserv) {
        return false;
    }
    let domain = from.rsplit_once('@').map_or("", |(_, d)| d);
    fields.any(|result| {
        let mut words = result.split_whitespace();
        let pass = words
            .next()
            .is_some_and(|w| w.eq_ignore_ascii_case("dmarc=pass"));
        pass && words
            .filter_map(|w| w.strip_prefix("header.from="))
            .all(|d| d.trim_matches('"').eq_ignore_ascii_case(domain))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(from: &str) -> Inbound {
        Inbound {
            from: Some(from.into()),
            subject: "photo".into(),
            text: "ACTD AUTO1".into(),
            ..Inbound::default()
        }
    }

    fn list() -> Vec<String> {
        vec!["Alice@Example.org".into(), "@team.example".into()]
    }

    fn policy(allow: &[String]) -> Policy<'_> {
        Policy {
            allow_from: allow,
            secret: "",
            trust_auth_results: "",
        }
    }

    #[test]
    fn allow_list_by_address_and_domain() {
        let allow = list();
        let p = policy(&allow);
        assert_eq!(
            authorise(&msg("alice@example.org"), &p).as_deref(),
            Ok("alice@example.org")
        );
        assert!(authorise(&msg("bob@team.example"), &p).is_ok());
        assert_eq!(
            authorise(&msg("mallory@example.org"), &p),
            Err(Refusal::NotAllowed("mallory@example.org".into()))
        );
        assert!(
            authorise(&msg("x@sub.team.example"), &p).is_err(),
            "subdomains are not the domain"
        );
        assert!(authorise(&msg("team.example"), &p).is_err());
        let none = Inbound::default();
        assert_eq!(authorise(&none, &p), Err(Refusal::NoSender));
    }

    #[test]
    fn the_secret_is_required_when_set() {
        let allow = list();
        let p = Policy {
            secret: "open-sesame",
            ..policy(&allow)
        };
        assert!(matches!(
            authorise(&msg("alice@example.org"), &p),
            Err(Refusal::NoSecret(_))
        ));
        let mut m = msg("alice@example.org");
        m.subject = "photo open-sesame".into();
        assert!(authorise(&m, &p).is_ok());
        let mut m = msg("alice@example.org");
        m.text = "ACTD open-sesame AUTO1".into();
        assert!(authorise(&m, &p).is_ok());
    }

    #[test]
    fn dmarc_pass_from_the_trusted_server_only() {
        let allow = list();
        let p = Policy {
            trust_auth_results: "mx.example.org",
            ..policy(&allow)
        };
        let mut m = msg("alice@example.org");
        assert!(matches!(authorise(&m, &p), Err(Refusal::NoDmarcPass(_))));
        m.auth_results = vec!["evil.example; dmarc=pass header.from=example.org".into()];
        assert!(
            authorise(&m, &p).is_err(),
            "another authserv-id is not trusted"
        );
        m.auth_results =
            vec!["mx.example.org; spf=pass; dmarc=fail header.from=example.org".into()];
        assert!(authorise(&m, &p).is_err());
        m.auth_results = vec!["mx.example.org; dmarc=pass header.from=other.example".into()];
        assert!(authorise(&m, &p).is_err(), "pass for another domain");
        m.auth_results =
            vec!["MX.example.org 1; spf=pass smtp.mailfrom=example.org; dmarc=pass (p=reject) header.from=example.org".into()];
        assert!(authorise(&m, &p).is_ok());
    }
}
