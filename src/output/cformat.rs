//! Text formats shared by the rawfile writer and the printed results: C's `%.15e` (what ngspice prints in ASCII
//! rawfiles) and the `ctime`-like date of a rawfile's `Date:` line.

use std::time::{SystemTime, UNIX_EPOCH};

/// `x` as C's `printf("%.15e", x)`: one digit, 15 decimals, `e`, sign, at least two exponent
/// digits (`-9.999999900000003e-06`). Non-finite values print as `nan`, `inf`, `-inf`.
pub fn format_c_e15(x: f64) -> String {
    format_c_e(x, 15)
}

/// `x` as C's `printf("%.*e", digits, x)` (see [`format_c_e15`]).
pub fn format_c_e(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    let rust = format!("{x:.digits$e}");
    let (mantissa, exponent) = rust.split_once('e').unwrap_or((rust.as_str(), "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let sign = if exponent < 0 { '-' } else { '+' };
    format!("{mantissa}e{sign}{:02}", exponent.unsigned_abs())
}

/// Now, in UTC, shaped like ngspice's `Date:` line: `Tue Feb 29 12:34:56  2000`.
pub fn rawfile_date_now() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    rawfile_date(secs)
}

/// Seconds since the Unix epoch (UTC) as `Www Mmm dd hh:mm:ss  yyyy`.
pub fn rawfile_date(unix_secs: u64) -> String {
    const DAYS: [&str; 7] = ["Thu", "Fri", "Sat", "Sun", "Mon", "Tue", "Wed"];
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let days = unix_secs / 86_400;
    let rem = unix_secs % 86_400;
    let (year, month, day) = civil_from_days(days);
    let weekday = DAYS.get((days % 7) as usize).copied().unwrap_or("???");
    let month_name = MONTHS
        .get(month.saturating_sub(1) as usize)
        .copied()
        .unwrap_or("???");
    format!(
        "{weekday} {month_name} {day:2} {:02}:{:02}:{:02}  {year}",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Days since 1970-01-01 to (year, month 1–12, day 1–31), proleptic Gregorian calendar
/// (H. Hinnant's era/day-of-era decomposition).
fn civil_from_days(days: u64) -> (u64, u64, u64) {
    let z = days + 719_468;
    let era = z / 146_097;
    let doe = z % 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + u64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_c_printf_shapes() {
        // Expected strings from C's printf("%.15e") (via Python's `%` operator, which calls it).
        assert_eq!(format_c_e15(0.0), "0.000000000000000e+00");
        assert_eq!(format_c_e15(1e-11), "9.999999999999999e-12");
        assert_eq!(format_c_e15(0.1), "1.000000000000000e-01");
        assert_eq!(
            format_c_e15(-9.999999900000003e-06),
            "-9.999999900000003e-06"
        );
        assert_eq!(format_c_e15(1.5e100), "1.500000000000000e+100");
        assert_eq!(format_c_e15(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn dates_are_civil_utc() {
        assert_eq!(rawfile_date(0), "Thu Jan  1 00:00:00  1970");
        // 2000-02-29 12:34:56 UTC was a Tuesday.
        assert_eq!(rawfile_date(951_827_696), "Tue Feb 29 12:34:56  2000");
    }
}
