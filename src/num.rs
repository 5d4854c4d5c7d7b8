//! Numbers as messages print them. `{}` of an f64 writes every digit of
//! its shortest round trip, so a refused `--years 1e300` would come back
//! as 301 digits and a computed slab size as seventeen; a message needs a
//! number a person reads at a glance and can type back.
//!
//! `Num` writes at most six significant digits (the formatter's
//! precision, `{:.3}`, asks for another count), without trailing zeros,
//! in scientific form (`1e300`, `5.06e31`, `1e-300`) where the magnitude
//! is 1e6 or more or under 1e-4, and `inf`, `-inf` and `NaN` as such.
//! Only messages use it: the numbers written into files (USD text, JSON
//! reports) keep every digit.

use std::fmt;

/// An f64 as a message prints it (the module's doc says how).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

/// Significant digits when the formatter asks for none.
const DIGITS: usize = 6;

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x.is_nan() {
            return f.write_str("NaN");
        }
        if x.is_infinite() {
            return f.write_str(if x > 0.0 { "inf" } else { "-inf" });
        }
        if x == 0.0 {
            return f.write_str("0");
        }
        let digits = f.precision().unwrap_or(DIGITS).clamp(1, 17);
        // Rounded to `digits` first, so that the exponent is the one of the
        // number printed (999999.7 is 1e6, not 1000000).
        let sci = format!("{:.*e}", digits - 1, x);
        let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        if !(-4..6).contains(&exp) {
            write!(f, "{}e{exp}", trim(mantissa))
        } else {
            let decimals = (digits as i32 - 1 - exp).max(0) as usize;
            f.write_str(trim(&format!("{x:.decimals$}")))
        }
    }
}

/// The shortest form of `x` in `Num`'s style, of six digits or more,
/// that reads back as `x` exactly (`0.1`, `1e-300`, `1.0000001`): for
/// values that a message must tell apart, such as the options a
/// checkpoint was made with against the run's own.
pub fn exact(x: f64) -> String {
    for digits in DIGITS..=17 {
        let text = format!("{:.digits$}", Num(x));
        if text.parse::<f64>().is_ok_and(|y| y == x) {
            return text;
        }
    }
    format!("{:.17}", Num(x))
}

/// `text` without the zeros that end its fraction, nor a bare point.
fn trim(text: &str) -> &str {
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text
    }
}

/// Three numbers as a message prints a point or direction: `(x, y, z)`,
/// each a `Num`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nums3(pub [f64; 3]);

impl fmt::Display for Nums3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.0.map(Num);
        write!(f, "({x}, {y}, {z})")
    }
}

impl From<glam::DVec3> for Nums3 {
    fn from(v: glam::DVec3) -> Nums3 {
        Nums3(v.to_array())
    }
}

/// A count as a message prints it: thousands apart (`786,432,000`), so
/// that a count of voxels reads at a glance. Values a user types back
/// (`--slabs 300`) are printed as plain integers instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Count(pub u64);

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let digits = self.0.to_string();
        let mut out = String::with_capacity(digits.len() + digits.len() / 3);
        for (i, c) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i).is_multiple_of(3) {
                out.push(',');
            }
            out.push(c);
        }
        f.write_str(&out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn show(x: f64) -> String {
        Num(x).to_string()
    }

    #[test]
    fn ordinary_numbers_keep_six_digits_without_trailing_zeros() {
        assert_eq!(show(100.0), "100");
        assert_eq!(show(100000.0), "100000");
        assert_eq!(show(0.5), "0.5");
        assert_eq!(show(-2.25), "-2.25");
        assert_eq!(show(0.01622664374193047), "0.0162266");
        assert_eq!(show(0.0251328125), "0.0251328");
        assert_eq!(show(1.0 / 3.0), "0.333333");
        assert_eq!(show(0.0001), "0.0001");
        assert_eq!(show(123456.4), "123456");
        assert_eq!(show(9.9999996), "10");
    }

    #[test]
    fn the_very_large_and_very_small_are_scientific() {
        assert_eq!(show(1e300), "1e300");
        assert_eq!(show(5.056e31), "5.056e31");
        assert_eq!(show(1e-300), "1e-300");
        assert_eq!(show(1e6), "1e6");
        assert_eq!(show(-2.5e9), "-2.5e9");
        assert_eq!(show(999999.7), "1e6");
        assert_eq!(show(0.00009999), "9.999e-5");
        assert_eq!(show(f64::MAX), "1.79769e308");
        assert_eq!(show(f64::MIN_POSITIVE), "2.22507e-308");
        assert_eq!(show(5e-324), "4.94066e-324");
    }

    #[test]
    fn zero_infinities_and_nan_are_named() {
        assert_eq!(show(0.0), "0");
        assert_eq!(show(-0.0), "0");
        assert_eq!(show(f64::INFINITY), "inf");
        assert_eq!(show(f64::NEG_INFINITY), "-inf");
        assert_eq!(show(f64::NAN), "NaN");
    }

    #[test]
    fn the_precision_asks_for_fewer_digits() {
        assert_eq!(format!("{:.3}", Num(0.01622664374193047)), "0.0162");
        assert_eq!(format!("{:.3}", Num(5.0564e31)), "5.06e31");
        assert_eq!(format!("{:.1}", Num(0.75)), "0.8");
    }

    #[test]
    fn no_message_number_runs_past_a_dozen_characters() {
        let mut x = 1e-320;
        while x < 1e308 {
            for v in [x, -x, x * 1.234_567_89] {
                let s = show(v);
                assert!(s.len() <= 13, "{v:e}: {s}");
                let back: f64 = s.parse().unwrap();
                assert!(
                    ((back - v) / v).abs() < 1e-5 || v.abs() < 1e-307,
                    "{v:e}: {s}"
                );
            }
            x *= 7.3;
        }
    }

    #[test]
    fn exact_forms_read_back_as_the_number() {
        assert_eq!(exact(1.0), "1");
        assert_eq!(exact(0.1), "0.1");
        assert_eq!(exact(1.0000001), "1.0000001");
        assert_eq!(exact(1e-300), "1e-300");
        assert_eq!(exact(f64::INFINITY), "inf");
        assert_eq!(exact(f64::NAN), "NaN");
        for x in [
            1.0 / 3.0,
            std::f64::consts::PI,
            123456.789,
            2.5e-7,
            f64::MAX,
        ] {
            assert_eq!(exact(x).parse::<f64>().unwrap(), x, "{x:e}");
        }
    }

    #[test]
    fn counts_are_written_in_thousands() {
        assert_eq!(Count(0).to_string(), "0");
        assert_eq!(Count(999).to_string(), "999");
        assert_eq!(Count(1000).to_string(), "1,000");
        assert_eq!(Count(786_432_000).to_string(), "786,432,000");
        assert_eq!(Count(u64::MAX).to_string(), "18,446,744,073,709,551,615");
    }

    #[test]
    fn points_are_three_numbers_in_parentheses() {
        assert_eq!(Nums3([0.0, -1.0, 1e300]).to_string(), "(0, -1, 1e300)");
        assert_eq!(
            Nums3::from(glam::DVec3::new(f64::NAN, 0.5, 2.0)).to_string(),
            "(NaN, 0.5, 2)"
        );
    }
}
