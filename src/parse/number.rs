//! SPICE numbers: `[+-]digits[.digits][e[+-]digits]` followed by an optional scale suffix
//! (case-insensitive `T`=1e12, `G`=1e9, `MEG`=1e6, `K`=1e3, `MIL`=25.4e-6, `M`=1e-3, `U`=1e-6,
//! `N`=1e-9, `P`=1e-12, `F`=1e-15, the micro sign `µ`=1e-6) and then any letters, which are
//! ignored (`10uF`, `2kOhm`).
//!
//! Besides the value, a scan reports the two classic traps ([`Trap`]): `1F` (femto, not farad)
//! and `1MOhm` (milli, not mega). Whether a trap deserves a warning depends on the field, so the
//! caller decides. Like ngspice, anything after the letters is ignored too (`1k5` is 1e3), but
//! reported ([`Scanned::ignored`]) so the caller can warn. Results that are not finite
//! (`1e999`, `1e308T`) are errors.

use nom::branch::alt;
use nom::character::complete::{alpha0, char, digit0, digit1, one_of};
use nom::combinator::opt;
use nom::{IResult, Parser};

/// A suffix that probably does not mean what the writer thought.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Trap {
    /// The suffix is a lone `F`/`f`: femto (1e-15), although it reads like "farad".
    Femto,
    /// `M` followed by `ohm`: milli (1e-3), although it reads like "megaohm".
    MilliOhm,
}

/// Unit words that may follow a number (and its scale factor) without being reported as
/// ignored: other letters (`1x`, `1pppm`, `2meter`) are ignored by ngspice too, but are more
/// likely a typo than a unit.
const UNIT_WORDS: &[&str] = &[
    "ohm", "ohms", "mho", "f", "farad", "farads", "h", "henry", "henries", "v", "volt", "volts",
    "a", "amp", "amps", "ampere", "amperes", "s", "sec", "secs", "second", "seconds", "hz", "deg",
    "degree", "degrees", "w", "watt", "watts",
];

/// The micro sign U+00B5, which ngspice 39 reads as the scale factor `u` (a Latin-1 byte 0xB5
/// is decoded to it); the Greek letter mu U+03BC is not a scale factor there and is ignored.
const MICRO: char = '\u{b5}';

/// A number read from text: the scaled value and the trap its suffix may hide.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Scanned<'a> {
    pub value: f64,
    pub trap: Option<Trap>,
    /// What ngspice ignores after the number, its scale factor and a unit word: `5` in
    /// `1k5`, `x` in `1x`, `pppm` in `1pppm`.
    pub ignored: Option<&'a str>,
}

/// Why a word that starts like a number is not one.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum NumberError {
    /// The word does not start with a number.
    Malformed,
    /// The value overflows an f64.
    NotFinite,
}

/// Whether `word` starts like a number (`1`, `.5`, `-2`, `+.5`), i.e. is meant as one.
pub(crate) fn looks_numeric(word: &str) -> bool {
    let rest = word.strip_prefix(['+', '-']).unwrap_or(word);
    let mut chars = rest.chars();
    match chars.next() {
        Some(c) if c.is_ascii_digit() => true,
        Some('.') => chars.next().is_some_and(|c| c.is_ascii_digit()),
        _ => false,
    }
}

/// The mantissa and exponent, as written: `-1.5e3`, `.5`, `2.`.
fn mantissa_exponent(input: &str) -> IResult<&str, &str> {
    let (rest, _) = (
        opt(one_of("+-")),
        alt((
            (digit1, opt((char('.'), digit0))).map(|_| ()),
            (char('.'), digit1).map(|_| ()),
        )),
        opt((one_of("eE"), opt(one_of("+-")), digit1)),
    )
        .parse(input)?;
    // Slice by hand: nom 8.0.0's `recognize` over this tuple returns a short slice.
    Ok((rest, consumed(input, rest)))
}

/// The part of `input` a parser consumed, given what it left.
pub(crate) fn consumed<'a>(input: &'a str, rest: &str) -> &'a str {
    input.get(..input.len() - rest.len()).unwrap_or_default()
}

/// Scan a number and its letters from the start of `input` (used inside expressions too);
/// returns the rest of the input.
pub(crate) fn scan_prefix(input: &str) -> IResult<&str, (f64, &str)> {
    let (after_digits, digits) = mantissa_exponent(input)?;
    let (rest, _) = opt(char(MICRO)).parse(after_digits)?;
    let (rest, _) = alpha0(rest)?;
    let letters = consumed(after_digits, rest);
    Ok((rest, (apply_scale(digits, split_scale(letters).0), letters)))
}

/// A suffix's factor: a power of ten, or the odd one out (mil = 25.4e-6).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    Pow10(i64),
    Mil,
}

/// The value of `digits` (matched by [`mantissa_exponent`]) times `scale`. Powers of ten are
/// folded into the decimal exponent, so `10u` is exactly the f64 nearest 1e-5 (as `1e-5` is);
/// overflow gives infinity.
fn apply_scale(digits: &str, scale: Scale) -> f64 {
    match scale {
        Scale::Pow10(0) => parse_f64(digits),
        Scale::Mil => parse_f64(digits) * 25.4e-6,
        Scale::Pow10(shift) => {
            let (mantissa, exponent) = match digits.find(['e', 'E']) {
                Some(i) => (&digits[..i], &digits[i + 1..]),
                None => (digits, "0"),
            };
            // Exponents beyond any f64 saturate (the result is then 0 or infinity anyway).
            let exponent = exponent
                .parse::<i64>()
                .unwrap_or(if exponent.starts_with('-') {
                    -100_000
                } else {
                    100_000
                });
            parse_scientific(mantissa, exponent.saturating_add(shift))
        }
    }
}

/// Rust's float parse, which reads everything [`mantissa_exponent`] matches.
fn parse_f64(text: &str) -> f64 {
    text.parse::<f64>().unwrap_or(f64::NAN)
}

/// `format!("{mantissa}e{exponent}").parse()`, the text assembled on the stack when it is
/// short (as it always is in practice: this runs for every suffixed number of the deck).
fn parse_scientific(mantissa: &str, exponent: i64) -> f64 {
    // The exponent's decimal digits, right-aligned.
    let mut digits = [0u8; 20];
    let mut start = digits.len();
    let mut rest = exponent.unsigned_abs();
    while start == digits.len() || rest > 0 {
        start -= 1;
        digits[start] = b'0' + (rest % 10) as u8;
        rest /= 10;
    }
    let sign: &[u8] = if exponent < 0 { b"-" } else { b"" };
    let mut buffer = [0u8; 64];
    let mut len = 0;
    for part in [mantissa.as_bytes(), b"e", sign, &digits[start..]] {
        let Some(slot) = buffer.get_mut(len..len + part.len()) else {
            return parse_f64(&format!("{mantissa}e{exponent}"));
        };
        slot.copy_from_slice(part);
        len += part.len();
    }
    match std::str::from_utf8(&buffer[..len]) {
        Ok(text) => parse_f64(text),
        Err(_) => parse_f64(&format!("{mantissa}e{exponent}")),
    }
}

/// Parse a whole word as a number (`10uF`, `1e-3`, `2.5MEG`).
pub(crate) fn parse_word(word: &str) -> Result<Scanned<'_>, NumberError> {
    let (rest, (value, letters)) = scan_prefix(word).map_err(|_| NumberError::Malformed)?;
    if !value.is_finite() {
        return Err(NumberError::NotFinite);
    }
    let scale_len = split_scale(letters).1;
    // After the scale factor first: usually nothing is left there (`1u`), which is a unit.
    let after_scale = letters.get(scale_len..).unwrap_or_default();
    let ignored = if is_unit(after_scale) || is_unit(letters) {
        rest
    } else {
        // Not a unit: everything after the scale factor is ignored (`letters` and `rest` end
        // `word`, and letters are ASCII).
        let letters_start = word.len() - rest.len() - letters.len();
        word.get(letters_start + scale_len..).unwrap_or(rest)
    };
    Ok(Scanned {
        value,
        trap: trap(letters),
        ignored: (!ignored.is_empty()).then_some(ignored),
    })
}

/// The factor a suffix starts with and the length of its letters (`(Pow10(0), 0)` when the
/// letters are not a scale factor).
fn split_scale(letters: &str) -> (Scale, usize) {
    if letters.starts_with(MICRO) {
        return (Scale::Pow10(-6), MICRO.len_utf8());
    }
    if starts_with_ignoring_case(letters, "meg") {
        return (Scale::Pow10(6), 3);
    }
    if starts_with_ignoring_case(letters, "mil") {
        return (Scale::Mil, 3);
    }
    let power = match letters.bytes().next().map(|b| b.to_ascii_lowercase()) {
        Some(b't') => 12,
        Some(b'g') => 9,
        Some(b'k') => 3,
        Some(b'm') => -3,
        Some(b'u') => -6,
        Some(b'n') => -9,
        Some(b'p') => -12,
        Some(b'f') => -15,
        _ => return (Scale::Pow10(0), 0),
    };
    (Scale::Pow10(power), 1)
}

fn trap(letters: &str) -> Option<Trap> {
    if letters.eq_ignore_ascii_case("f") {
        Some(Trap::Femto)
    } else if starts_with_ignoring_case(letters, "mohm") {
        Some(Trap::MilliOhm)
    } else {
        None
    }
}

/// Whether `letters` are empty or a unit word, ignoring ASCII case.
fn is_unit(letters: &str) -> bool {
    letters.is_empty() || UNIT_WORDS.iter().any(|w| w.eq_ignore_ascii_case(letters))
}

/// `text.to_ascii_lowercase().starts_with(lower_prefix)`, without allocating.
fn starts_with_ignoring_case(text: &str, lower_prefix: &str) -> bool {
    text.as_bytes()
        .get(..lower_prefix.len())
        .is_some_and(|head| head.eq_ignore_ascii_case(lower_prefix.as_bytes()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(word: &str) -> f64 {
        match parse_word(word) {
            Ok(s) => s.value,
            Err(e) => panic!("{word}: {e:?}"),
        }
    }

    /// ngspice 39.3 reads `2µ`, `2µF` and `1µs` as micro (see golden/NGSPICE-FACTS.md), and
    /// ignores a Greek mu and what follows the scale factor (`2µ5`, `2Mµ`).
    #[test]
    fn micro_sign_is_the_micro_scale_factor() {
        assert_eq!(value("2µ"), 2e-6);
        assert_eq!(value("2µF"), 2e-6);
        assert_eq!(value("1µs"), 1e-6);
        assert_eq!(
            parse_word("2µ5").map(|s| (s.value, s.ignored)),
            Ok((2e-6, Some("5")))
        );
        assert_eq!(
            parse_word("2Mµ").map(|s| (s.value, s.ignored)),
            Ok((2e-3, Some("µ")))
        );
        assert_eq!(
            parse_word("2μ").map(|s| (s.value, s.ignored)),
            Ok((2.0, Some("μ")))
        );
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn plain_forms() {
        assert_eq!(value("1"), 1.0);
        assert_eq!(value("-2.5"), -2.5);
        assert_eq!(value("+3"), 3.0);
        assert_eq!(value("1e-3"), 1e-3);
        assert_eq!(value("1E3"), 1e3);
        assert_eq!(value(".5"), 0.5);
        assert_eq!(value("-.5"), -0.5);
        assert_eq!(value("2."), 2.0);
    }

    #[test]
    fn suffix_table_case_insensitive() {
        let table = [
            ("T", 1e12),
            ("G", 1e9),
            ("MEG", 1e6),
            ("K", 1e3),
            ("MIL", 25.4e-6),
            ("M", 1e-3),
            ("U", 1e-6),
            ("N", 1e-9),
            ("P", 1e-12),
            ("F", 1e-15),
        ];
        for (suffix, factor) in table {
            for s in [suffix.to_string(), suffix.to_ascii_lowercase()] {
                assert!(close(value(&format!("3{s}")), 3.0 * factor), "3{s}");
            }
        }
        assert!(close(value("2.5mil"), 63.5e-6));
        assert!(close(value("1Meg"), 1e6));
        // Suffixes shift the decimal exponent: results are correctly rounded.
        assert_eq!(value("10u"), 1e-5);
        assert_eq!(value("4.7u"), 4.7e-6);
        assert_eq!(value("1.5e-3k"), 1.5);
        assert_eq!(value("1e-99999999999999999999k"), 0.0);
    }

    #[test]
    fn trailing_letters_are_ignored() {
        assert!(close(value("10uF"), 1e-5));
        assert!(close(value("2kOhm"), 2e3));
        assert!(close(value("1MegOhm"), 1e6));
        assert!(close(value("1MOhm"), 1e-3));
        assert!(close(value("5V"), 5.0));
        assert!(close(value("1e3Hz"), 1e3));
    }

    #[test]
    fn traps() {
        assert_eq!(parse_word("1F").map(|s| s.trap), Ok(Some(Trap::Femto)));
        assert_eq!(parse_word("1f").map(|s| s.trap), Ok(Some(Trap::Femto)));
        assert_eq!(parse_word("1fF").map(|s| s.trap), Ok(None));
        assert_eq!(
            parse_word("1MOhm").map(|s| s.trap),
            Ok(Some(Trap::MilliOhm))
        );
        assert_eq!(
            parse_word("1mohm").map(|s| s.trap),
            Ok(Some(Trap::MilliOhm))
        );
        assert_eq!(parse_word("1MegOhm").map(|s| s.trap), Ok(None));
        assert_eq!(parse_word("1m").map(|s| s.trap), Ok(None));
    }

    #[test]
    fn malformed_ignored_and_overflow() {
        let k5 = parse_word("1k5").map(|s| (s.value, s.ignored));
        assert_eq!(k5, Ok((1e3, Some("5"))));
        assert_eq!(parse_word("1.2.3").map(|s| s.ignored), Ok(Some(".3")));
        assert_eq!(parse_word("1k").map(|s| s.ignored), Ok(None));
        let ignored = |w| parse_word(w).map(|s| s.ignored);
        for quiet in [
            "10uF", "2kOhm", "5V", "1e3Hz", "0.5ms", "1Meg", "3mil", "1mA", "1ohm",
        ] {
            assert_eq!(ignored(quiet), Ok(None), "{quiet}");
        }
        assert_eq!(ignored("1x"), Ok(Some("x")));
        assert_eq!(ignored("1pppm"), Ok(Some("ppm")));
        assert_eq!(ignored("2meter"), Ok(Some("eter")));
        assert_eq!(ignored("1the0"), Ok(Some("he0")));
        assert_eq!(parse_word("abc"), Err(NumberError::Malformed));
        assert_eq!(parse_word("1e999"), Err(NumberError::NotFinite));
        assert_eq!(parse_word("1e308T"), Err(NumberError::NotFinite));
    }

    #[test]
    fn long_mantissas_with_a_suffix() {
        // Past the stack buffer of `apply_scale`: the same value as the unsuffixed form.
        let digits = "1234567890".repeat(10);
        assert_eq!(
            value(&format!("{digits}.5k")),
            format!("{digits}.5e3").parse::<f64>().unwrap()
        );
        assert_eq!(
            value(&format!("0.{digits}u")),
            format!("0.{digits}e-6").parse::<f64>().unwrap()
        );
        assert_eq!(value("1.25e-3Meg"), 1250.0);
        for (mantissa, exponent) in [("1", 0), ("2.5", -12), ("-7", 308), ("0.5", i64::MIN)] {
            let expected = format!("{mantissa}e{exponent}").parse::<f64>().unwrap();
            assert_eq!(parse_scientific(mantissa, exponent), expected);
        }
        assert_eq!(parse_scientific("1", i64::MAX), f64::INFINITY);
    }

    #[test]
    fn numeric_look() {
        assert!(looks_numeric("1k"));
        assert!(looks_numeric("-.5"));
        assert!(!looks_numeric("k1"));
        assert!(!looks_numeric("-"));
        assert!(!looks_numeric("."));
    }
}
