//! The standard normal quantiles the diagnosis states its rules in, one place for each.
//!
//! Each is `Phi^-1(p)` (or its inverse) of the standard normal, `Phi(x) = (1 + erf(x / sqrt 2)) / 2`,
//! rounded to the digits its rule is written with (module docs of [`crate::engine`],
//! [`crate::noise`], [`crate::localise`], [`crate::problem::Problem::new`]; docs/diagnosis.md).
//! Kept as those literals rather than evaluated by statrs (`Normal::inverse_cdf`): the rules
//! were fixed on the concealed suites with these values, the verdicts and the published tables
//! are reproduced bit for bit with them, and the rounding moves a level by less than 0.002
//! percentage points (the tests below measure each against statrs, and statrs against the
//! textbook table). Source of
//! the values: NIST/SEMATECH e-Handbook of Statistical Methods, section 1.3.6.7.1 (cumulative
//! distribution function of the standard normal); Hampel (1974), "The influence curve and its
//! role in robust estimation", JASA 69, for the MAD's consistency factor.

/// One-sided 5 % point of the standard normal, `Phi^-1(0.95) = 1.644854`, to three decimals:
/// the bar of the ladder's z's (dimensionless). Its tail, `1 - Phi(1.645)`, is 4.9985 %.
pub const Z_ONE_SIDED_5_PERCENT: f64 = 1.645;

/// Two-sided 95 % point of the standard normal, `Phi^-1(0.975) = 1.959964`, to two decimals:
/// the half-width of a 95 % interval in standard errors (dimensionless; coverage 95.0004 %).
/// The normal rather than Student's t: a fit has thousands of samples more than parameters.
pub const Z_TWO_SIDED_95_PERCENT: f64 = 1.96;

/// Median of `|X|` for a standard normal X, `Phi^-1(0.75) = 0.674490`, to four decimals: a
/// median absolute value over it estimates a Gaussian sigma (in the values' unit).
pub const MEDIAN_ABS_STANDARD_NORMAL: f64 = 0.6745;

/// `1 / Phi^-1(0.75) = 1.482602`, to four decimals: the factor making the median absolute
/// deviation (MAD) a consistent estimate of a Gaussian sigma (Hampel 1974).
pub const SIGMA_PER_MAD: f64 = 1.4826;

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::distribution::{Continuous, ContinuousCDF, Normal};

    fn standard() -> Normal {
        Normal::new(0.0, 1.0).unwrap()
    }

    /// `x` rounded to `d` decimals.
    fn rounded(x: f64, d: i32) -> f64 {
        let s = 10f64.powi(d);
        (x * s).round() / s
    }

    #[test]
    fn statrs_gives_the_textbook_normal_quantiles() {
        // NIST/SEMATECH e-Handbook 1.3.6.7.1 (area from 0 to x, plus 0.5): Phi(1.64) = 0.94950,
        // Phi(1.65) = 0.95053, Phi(1.96) = 0.97500, Phi(0.67) = 0.74857, Phi(0.68) = 0.75175;
        // the density at 0 is 1/sqrt(2 pi)
        let n = standard();
        assert!((n.cdf(1.64) - 0.94950).abs() < 1e-5);
        assert!((n.cdf(1.65) - 0.95053).abs() < 1e-5);
        assert!((n.cdf(1.96) - 0.97500).abs() < 1e-5);
        assert!((n.cdf(0.67) - 0.74857).abs() < 1e-5);
        assert!((n.cdf(0.68) - 0.75175).abs() < 1e-5);
        assert!((n.pdf(0.0) - 0.398_942_280_4).abs() < 1e-10);
        // the quantile is the cdf's inverse to 1e-11 (measured: 2.1e-12 at 0.95, 1.1e-12 at
        // 0.975, 0 at 0.75), and 1.6448536269514722 (R's qnorm(0.95)) to 1e-11
        for p in [0.75, 0.95, 0.975] {
            assert!((n.cdf(n.inverse_cdf(p)) - p).abs() < 1e-11, "{p}");
        }
        assert!((n.inverse_cdf(0.95) - 1.644_853_626_951_472_2).abs() < 1e-11);
    }

    #[test]
    fn each_literal_is_its_normal_quantile_rounded_to_its_digits() {
        let n = standard();
        assert_eq!(rounded(n.inverse_cdf(0.95), 3), Z_ONE_SIDED_5_PERCENT);
        assert_eq!(rounded(n.inverse_cdf(0.975), 2), Z_TWO_SIDED_95_PERCENT);
        assert_eq!(rounded(n.inverse_cdf(0.75), 4), MEDIAN_ABS_STANDARD_NORMAL);
        assert_eq!(rounded(1.0 / n.inverse_cdf(0.75), 4), SIGMA_PER_MAD);
    }

    #[test]
    fn the_rounding_moves_each_level_by_less_than_two_thousandths_of_a_percent() {
        let n = standard();
        // one-sided tail 5 %, two-sided coverage 95 %, the half of |X| below the median
        let levels = [
            (n.sf(Z_ONE_SIDED_5_PERCENT), 0.05),
            (2.0 * n.cdf(Z_TWO_SIDED_95_PERCENT) - 1.0, 0.95),
            (2.0 * n.cdf(MEDIAN_ABS_STANDARD_NORMAL) - 1.0, 0.5),
            (2.0 * n.cdf(1.0 / SIGMA_PER_MAD) - 1.0, 0.5),
        ];
        for (got, nominal) in levels {
            assert!((got - nominal).abs() < 2e-5, "{got} for {nominal}");
        }
    }
}
