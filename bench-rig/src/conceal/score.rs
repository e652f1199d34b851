//! How a diagnosis of a concealed case is scored: what it named first ([`outcome`]), what the
//! right answer is ([`expected`]), and whether they agree ([`is_right`]). One place, used by the
//! acceptance test of the independent suite and by the detectability table ([`super::detect`]).

use super::cases::{Case, Role};
use diagnosis::{Report, Verdict};

/// What a report says, in one string: the first rung's effect (with " (ambiguous with B)"
/// when the report declares that the held-out data cannot tell it from B, and
/// " (unexplained)" when a channel stays above the noise after it), "nothing", or
/// "unexplained" when a channel stays above the noise with nothing named.
pub fn outcome(report: &Report) -> String {
    let first = report.first_named().map(|r| r.added.clone());
    let alias = match &report.verdict {
        Verdict::Named {
            ambiguous_with: Some((b, _)),
            ..
        } => format!(" ({AMBIGUOUS}{b})"),
        _ => String::new(),
    };
    match (report.verdict.kind(), first) {
        ("unexplained", None) => "unexplained".to_string(),
        ("unexplained", Some(f)) => format!("{f} (unexplained)"),
        (_, Some(f)) => format!("{f}{alias}"),
        (_, None) => "nothing".to_string(),
    }
}

/// How [`outcome`] writes a declared ambiguity.
const AMBIGUOUS: &str = "ambiguous with ";

/// The right answer for a case: the library's family name (a prefix of the rung's `added`),
/// or "nothing" (no mismatch beyond the drift) or "unexplained" (a mismatch the library does
/// not explain: the nuisances).
pub fn expected(c: &Case) -> &'static str {
    match c.name.as_str() {
        "backlash" => "backlash",
        "transport-delay" => "transport delay",
        "dead-band" => "dead zone",
        "missed-steps" => "missed steps above a rate",
        "inlet-probe-offset" => "sensor offset at inlet",
        "inlet-probe-lag" => "sensor lag at inlet",
        "inlet-probe-saturation" => "sensor saturation",
        "weir-pot-offset" => "sensor offset at weir",
        "sea-spill" => "overflow at sea",
        "lagoon-leakage" => "leakage at lagoon",
        "pump-curve" => "pump curve",
        "head-dependent-cq" => "head-dependent discharge coefficient",
        "inlet-inertia" => "inlet water inertia",
        "sea-seiche" => "basin seiche mode at sea",
        "lagoon-spill" => "overflow at lagoon",
        "sea-leak" => "pump curve",
        "inlet-seiche" => "basin seiche mode at lagoon",
        "sea-probe-offset" => "sensor offset at sea",
        "sea-probe-lag" => "sensor lag at sea",
        _ => match c.role {
            Role::Null | Role::UnderTheFloor => "nothing",
            _ => "unexplained",
        },
    }
}

/// Whether `got` (an [`outcome`]) is the right answer for `c`: the expected family on the
/// first rung, "nothing" on a null, a stated unexplained mismatch on a nuisance.
pub fn is_right(c: &Case, got: &str) -> bool {
    match expected(c) {
        "nothing" => got == "nothing",
        "unexplained" => got == "unexplained" || got.ends_with("(unexplained)"),
        family => got.starts_with(family) || got.contains(&format!("({AMBIGUOUS}{family}")),
    }
}

/// Whether `got` is right only through its declared ambiguity (the first rung names the
/// alias, the report says the data cannot tell it from the right answer).
pub fn right_as_ambiguity(c: &Case, got: &str) -> bool {
    is_right(c, got) && !got.starts_with(expected(c)) && got.contains(AMBIGUOUS)
}

/// The family an outcome names (one of `families`, else the outcome up to " at ").
pub fn family_of(got: &str, families: &[&str]) -> String {
    families
        .iter()
        .find(|f| got.starts_with(**f))
        .map(|f| f.to_string())
        .unwrap_or_else(|| got.split(" at ").next().unwrap_or(got).to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conceal::suite::case_named;

    #[test]
    fn a_family_is_right_only_as_the_first_rung_and_a_nuisance_only_when_unexplained() {
        let b = case_named("backlash", 1.0).unwrap();
        assert!(is_right(&b, "backlash at between lead screw and weir"));
        assert!(!is_right(&b, "dead zone at drive"));
        assert!(!is_right(&b, "nothing"));
        let n = case_named("null-1", 1.0).unwrap();
        assert!(is_right(&n, "nothing") && !is_right(&n, "backlash"));
        let ps = case_named("pot-scale", 1.0).unwrap();
        assert!(is_right(&ps, "unexplained"));
        assert!(is_right(
            &ps,
            "transport delay at command -> drive (unexplained)"
        ));
        assert!(!is_right(&ps, "transport delay at command -> drive"));
        assert!(!is_right(&ps, "nothing"));
        let sv = case_named("saint-venant", 1.0).unwrap();
        assert!(is_right(&sv, "nothing") && !is_right(&sv, "unexplained"));
        let o = case_named("inlet-probe-offset", 1.0).unwrap();
        let alias =
            "sensor offset at sea level probe (ambiguous with sensor offset at inlet level probe)";
        assert!(is_right(&o, alias) && right_as_ambiguity(&o, alias));
        assert!(!is_right(&o, "sensor offset at sea level probe"));
        assert!(!is_right(
            &o,
            "backlash at screw (ambiguous with sensor lag at inlet)"
        ));
        assert!(
            !is_right(&sv, alias),
            "a declared ambiguity is not unexplained"
        );
    }
}
