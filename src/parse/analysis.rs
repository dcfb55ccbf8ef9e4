//! The `.dc` and `.ac` analysis cards:
//!
//! ```text
//! .dc SRC start stop step [SRC2 start2 stop2 step2]     SRC: a V or I source,
//!                                                        `param NAME`, or `temp`
//! .ac dec|oct|lin N fstart fstop
//! ```

use super::ast::{AcCard, AcSpacing, DcCard, DcSweepCard, DcTarget};
use super::diag::Diag;
use super::fields::{Fields, Unit};

const DC_USAGE: &str = "(.dc SRC start stop step [SRC2 start2 stop2 step2])";
const AC_USAGE: &str = "(.ac dec|oct|lin N fstart fstop)";

pub(crate) fn dc(f: &mut Fields<'_, '_>) -> Result<DcCard, Diag> {
    let span = f.span();
    let mut sweeps = Vec::new();
    while !f.at_end() {
        if sweeps.len() == 2 {
            return Err(f.error_here(format!(
                "at most two sweeps in .dc {DC_USAGE}, found more fields"
            )));
        }
        let head = f.word(format_args!("expected a source to sweep {DC_USAGE}"))?;
        let target = if head.is_keyword("param") {
            let name = f.word(format_args!("expected a parameter name after .dc param"))?;
            DcTarget::Param(name.text.to_ascii_lowercase())
        } else if head.is_keyword("temp") {
            DcTarget::Temp
        } else {
            DcTarget::Source(head.text.to_string())
        };
        let mut values = Vec::with_capacity(3);
        for what in ["start", "stop", "step"] {
            f.skip_commas();
            values.push(f.value(
                format_args!("expected the {what} value of .dc {} {DC_USAGE}", head.text),
                Unit::Other,
            )?);
        }
        let mut values = values.into_iter();
        if let (Some(start), Some(stop), Some(step)) = (values.next(), values.next(), values.next())
        {
            sweeps.push(DcSweepCard {
                target,
                start,
                stop,
                step,
            });
        }
    }
    if sweeps.is_empty() {
        return Err(f.error_here(format!("expected a source to sweep {DC_USAGE}")));
    }
    Ok(DcCard { sweeps, span })
}

pub(crate) fn ac(f: &mut Fields<'_, '_>) -> Result<AcCard, Diag> {
    let span = f.span();
    let kind = f.word(format_args!(
        "expected dec, oct or lin after .ac {AC_USAGE}"
    ))?;
    let spacing = match kind.text.to_ascii_lowercase().as_str() {
        "dec" => AcSpacing::Dec,
        "oct" => AcSpacing::Oct,
        "lin" => AcSpacing::Lin,
        _ => {
            return Err(f.error_at(
                &kind,
                format!(
                    "unknown .ac sweep '{}' (expected dec, oct or lin) {AC_USAGE}",
                    kind.text
                ),
            ))
        }
    };
    let points = f.value(
        format_args!("expected the number of points of .ac {AC_USAGE}"),
        Unit::Other,
    )?;
    let fstart = f.value(
        format_args!("expected fstart for .ac {AC_USAGE}"),
        Unit::Other,
    )?;
    let fstop = f.value(
        format_args!("expected fstop for .ac {AC_USAGE}"),
        Unit::Other,
    )?;
    f.expect_end(".ac fstop")?;
    Ok(AcCard {
        spacing,
        points,
        fstart,
        fstop,
        span,
    })
}
