//! Dot cards: `.tran TSTEP TSTOP [TSTART [TMAX]] [UIC]`, `.ic v(n)=x …`,
//! `.options`/`.option`/`.opt` (`name=value`, `name`, `method=gear`), `.op`, `.save …`,
//! `.print ANALYSIS …`, `.model NAME TYPE[(]p=v …[)]`, `.param a=1 b={a*2}`, `.dc`, `.ac`
//! ([`super::analysis`]), `.meas`/`.measure` ([`super::measure`]),
//! `.subckt NAME ports… [params:] [p=v …]` and `.ends [NAME]`, `.func` ([`super::func`]),
//! `.global n…`, `.temp 27`, `.if`/`.elseif`/`.else`/`.endif` ([`super::conditional`]).
//! Analyses hemospice does not have (`.pz`, `.noise`, …) are refused by name; other dot cards
//! are skipped with a warning (ngspice accepts many that do not matter here). `.include`,
//! `.lib`, `.control` and `.end` are handled while reading lines (`super::cards`).

use super::ast::{
    IcEntry, Item, ModelDef, OptionEntry, OptionValue, ParamAssign, Span, SubcktDef, TranCard,
    Value,
};
use super::cards::{Card, Kind};
use super::conditional;
use super::diag::Diag;
use super::fields::{Fields, Unit, Warnings};
use super::instance::NOMINAL_CELSIUS;
use super::number;

/// What a dot card contributes to the deck.
#[derive(Debug)]
pub(crate) enum Directive {
    Item(Box<Item>),
    /// `.subckt`: a definition whose items follow, up to its `.ends`.
    SubcktStart(SubcktDef),
    /// `.ends [NAME]`: the name as written and where it is.
    Ends {
        name: Option<String>,
        span: Span,
    },
    /// `.if (cond)`: a conditional block opens.
    If(Value, Span),
    /// `.elseif (cond)`
    ElseIf(Value, Span),
    /// `.else`
    Else(Span),
    /// `.endif`
    EndIf(Span),
    /// Skipped (with a warning).
    Ignored,
}

/// Analyses hemospice does not run: a deck that asks for one is refused.
const UNSUPPORTED_ANALYSES: [&str; 7] = [".pz", ".noise", ".sp", ".sens", ".disto", ".tf", ".pss"];

/// Analyses and cards ngspice knows that hemospice does not run.
const UNSUPPORTED: [&str; 7] = [
    ".four", ".nodeset", ".width", ".csparam", ".probe", ".plot", ".endl",
];

/// Parse a card whose first field starts with `.`.
pub(crate) fn parse(card: &Card<'_>, warnings: &mut Warnings) -> Result<Directive, Diag> {
    let mut f = Fields::new(card, warnings);
    let head = f.word("expected a dot card")?;
    let keyword = head.text.to_ascii_lowercase();
    let span = f.span();
    let item = match keyword.as_str() {
        ".tran" => Item::Tran(tran(&mut f)?),
        ".ic" => Item::Ic(ic(&mut f)?, span),
        ".options" | ".option" | ".opt" => Item::Options(options(&mut f)?, span),
        ".op" => {
            f.expect_end(".op")?;
            Item::Op(span)
        }
        ".save" => Item::Save(vectors(&mut f, ".save")?, span),
        ".dc" => Item::Dc(Box::new(super::analysis::dc(&mut f)?)),
        ".ac" => Item::Ac(Box::new(super::analysis::ac(&mut f)?)),
        ".meas" | ".measure" => match super::measure::parse(&mut f)? {
            Some(card) => Item::Meas(Box::new(card)),
            None => return Ok(Directive::Ignored),
        },
        ".print" => {
            let analysis = f.word("expected an analysis after .print (e.g. .print tran v(out))")?;
            if f.peek().is_some_and(|t| t.is_punct('(')) {
                return Err(f.error_at(
                    &analysis,
                    "expected an analysis after .print (e.g. .print tran v(out))",
                ));
            }
            Item::Print {
                analysis: analysis.text.to_string(),
                vectors: vectors(&mut f, ".print")?,
                span,
            }
        }
        ".model" => Item::Model(model(&mut f)?),
        ".param" => Item::Param(params(&mut f)?, span),
        ".subckt" => return subckt(&mut f).map(Directive::SubcktStart),
        ".ends" => {
            let name = match f.next() {
                Some(t) if t.is_word() => Some(t.text.to_string()),
                Some(t) => return Err(f.error_at(&t, "expected a subcircuit name after .ends")),
                None => None,
            };
            f.expect_end(".ends NAME")?;
            return Ok(Directive::Ends { name, span });
        }
        ".func" => Item::Func(super::func::parse(&mut f)?),
        ".global" => Item::Global(node_list(&mut f, ".global")?, span),
        ".temp" => {
            temperature(&mut f)?;
            return Ok(Directive::Ignored);
        }
        ".if" => return conditional::condition(&mut f, &head).map(|c| Directive::If(c, span)),
        ".elseif" => {
            return conditional::condition(&mut f, &head).map(|c| Directive::ElseIf(c, span))
        }
        ".else" => {
            f.expect_end(".else")?;
            return Ok(Directive::Else(span));
        }
        ".endif" => {
            f.expect_end(".endif")?;
            return Ok(Directive::EndIf(span));
        }
        analysis if UNSUPPORTED_ANALYSES.contains(&analysis) => {
            return Err(f.error_at(&head, format!("{analysis} analysis is not supported")));
        }
        _ => {
            let message = if UNSUPPORTED.contains(&keyword.as_str()) {
                format!(
                    "'{}' is not supported by hemospice; card ignored",
                    head.text
                )
            } else {
                format!("unknown card '{}' ignored", head.text)
            };
            f.warn(&head, message);
            return Ok(Directive::Ignored);
        }
    };
    Ok(Directive::Item(Box::new(item)))
}

/// `.global n1 n2 …`: at least one node name.
fn node_list(f: &mut Fields<'_, '_>, card: &str) -> Result<Vec<String>, Diag> {
    let mut nodes = vec![f
        .word(format_args!("expected a node name after {card}"))?
        .text
        .to_string()];
    while !f.at_end() {
        nodes.push(
            f.word(format_args!("expected a node name in {card}"))?
                .text
                .to_string(),
        );
    }
    Ok(nodes)
}

/// `.temp T`: only the nominal temperature is simulated, so only it is accepted.
fn temperature(f: &mut Fields<'_, '_>) -> Result<(), Diag> {
    let Some(t) = f.peek() else {
        return Err(f.error_here("expected a temperature (°C) after .temp"));
    };
    let value = f.value("expected a temperature (°C) after .temp", Unit::Other)?;
    f.expect_end(".temp T")?;
    if value == Value::Number(NOMINAL_CELSIUS) {
        Ok(())
    } else {
        Err(f.error_at(
            &t,
            format!(
                ".temp {}: a circuit temperature other than the nominal 27 °C is not supported",
                t.display()
            ),
        ))
    }
}

fn tran(f: &mut Fields<'_, '_>) -> Result<TranCard, Diag> {
    const USAGE: &str = "(.tran TSTEP TSTOP [TSTART [TMAX]] [UIC])";
    let names = ["TSTEP", "TSTOP", "TSTART", "TMAX"];
    let mut values: Vec<Value> = Vec::new();
    let mut uic = false;
    while let Some(t) = f.peek() {
        if t.is_keyword("uic") {
            f.next();
            uic = true;
        } else if f.value_ahead() {
            let Some(name) = names.get(values.len()) else {
                return Err(f.error_at(
                    &t,
                    format!("extra field '{}' after .tran TMAX {USAGE}", t.text),
                ));
            };
            values.push(f.value(
                format_args!("expected {name} for .tran {USAGE}"),
                Unit::Other,
            )?);
        } else if t.kind == Kind::Word {
            // Reports inf/nan as such, anything else as an unknown word.
            f.value_of(&t, Unit::Other)?;
            return Err(f.error_at(
                &t,
                format!("unknown parameter '{}' for .tran {USAGE}", t.text),
            ));
        } else {
            return Err(f.error_at(&t, format!("unexpected '{}' in .tran {USAGE}", t.display())));
        }
    }
    let span = f.span();
    let given = values.len();
    let mut values = values.into_iter();
    let (Some(tstep), Some(tstop)) = (values.next(), values.next()) else {
        let missing = if given == 0 {
            "TSTEP and TSTOP"
        } else {
            "TSTOP"
        };
        return Err(f.error_here(format!("expected {missing} for .tran {USAGE}")));
    };
    Ok(TranCard {
        tstep,
        tstop,
        tstart: values.next(),
        tmax: values.next(),
        uic,
        span,
    })
}

fn ic(f: &mut Fields<'_, '_>) -> Result<Vec<IcEntry>, Diag> {
    const WHAT: &str = "expected v(node)=value in .ic";
    let mut entries = Vec::new();
    loop {
        f.skip_commas();
        let Some(v) = f.next() else {
            break;
        };
        if !v.is_keyword("v") || !f.eat_punct('(') {
            return Err(f.error_at(&v, format!("{WHAT}, found '{}'", v.display())));
        }
        let node = f.word(WHAT)?;
        if !f.eat_punct(')') {
            return Err(f.expected(format!("expected ')' after v({} in .ic", node.text)));
        }
        if !f.eat_punct('=') {
            return Err(f.expected(format!("expected '=' after v({}) in .ic", node.text)));
        }
        let value = f.value(
            format_args!("expected a value for v({}) in .ic", node.text),
            Unit::Other,
        )?;
        entries.push(IcEntry {
            node: node.text.to_string(),
            value,
        });
    }
    if entries.is_empty() {
        return Err(f.error_here(WHAT));
    }
    Ok(entries)
}

fn options(f: &mut Fields<'_, '_>) -> Result<Vec<OptionEntry>, Diag> {
    let mut entries = Vec::new();
    loop {
        f.skip_commas();
        if f.at_end() {
            return Ok(entries);
        }
        let name = f.word("expected an option name in .options")?;
        let value = if f.eat_punct('=') {
            let Some(t) = f.next() else {
                return Err(f.error_here(format!("expected a value for option '{}'", name.text)));
            };
            match f.value_of(&t, Unit::Other)? {
                Some(v) => OptionValue::Number(v),
                None if t.kind == Kind::Word || t.kind == Kind::Quoted => {
                    OptionValue::Word(t.text.to_string())
                }
                None => {
                    return Err(f.error_at(
                        &t,
                        format!(
                            "expected a value for option '{}', found '{}'",
                            name.text, t.text
                        ),
                    ))
                }
            }
        } else {
            OptionValue::Flag
        };
        entries.push(OptionEntry {
            name: name.text.to_string(),
            value,
        });
    }
}

/// Output vectors as written: `v(a)`, `i(v1)`, `v(a,b)`, `all`, `a`.
fn vectors(f: &mut Fields<'_, '_>, card: &str) -> Result<Vec<String>, Diag> {
    let mut out = Vec::new();
    loop {
        f.skip_commas();
        let Some(t) = f.next() else {
            return Ok(out);
        };
        if !t.is_word() {
            return Err(f.error_at(
                &t,
                format!(
                    "expected an output vector in {card}, found '{}'",
                    t.display()
                ),
            ));
        }
        if !f.eat_punct('(') {
            out.push(t.text.to_string());
            continue;
        }
        let mut args = Vec::new();
        loop {
            f.skip_commas();
            match f.next() {
                Some(a) if a.is_word() => args.push(a.text),
                Some(a) if a.is_punct(')') => break,
                Some(a) => {
                    return Err(f.error_at(
                        &a,
                        format!(
                            "unexpected '{}' in {card} vector {}(…)",
                            a.display(),
                            t.text
                        ),
                    ))
                }
                None => {
                    return Err(
                        f.error_at(&t, format!("unclosed '(' in {card} vector {}(…)", t.text))
                    )
                }
            }
        }
        out.push(format!("{}({})", t.text, args.join(",")));
    }
}

fn model(f: &mut Fields<'_, '_>) -> Result<ModelDef, Diag> {
    let span = f.span();
    let name = f.word("expected a model name after .model (.model NAME TYPE(p=v …))")?;
    let kind = f.word(format_args!(
        "expected a model type after .model {} (e.g. D, sidiode)",
        name.text
    ))?;
    let owner = format!(".model {}", name.text);
    let open = f.peek().filter(|t| t.is_punct('('));
    if open.is_some() {
        f.next();
    }
    let mut params = Vec::new();
    loop {
        f.skip_commas();
        match f.peek() {
            None => {
                if let Some(open) = open {
                    return Err(f.error_at(&open, format!("unclosed '(' in {owner}")));
                }
                break;
            }
            Some(t) if t.is_punct(')') && open.is_some() => {
                f.next();
                f.expect_end(&format!("the ')' of {owner}"))?;
                break;
            }
            Some(_) => params.push(f.assignment(&owner, Unit::Other)?),
        }
    }
    Ok(ModelDef {
        name: name.text.to_string(),
        kind: kind.text.to_string(),
        params,
        span,
    })
}

fn params(f: &mut Fields<'_, '_>) -> Result<Vec<ParamAssign>, Diag> {
    let mut out = Vec::new();
    loop {
        f.skip_commas();
        if f.at_end() {
            break;
        }
        let name = f.word("expected name=value in .param")?;
        if !f.eat_punct('=') {
            return Err(f.expected(format!("expected '=' after '{}' in .param", name.text)));
        }
        let Some(t) = f.next() else {
            return Err(f.error_here(format!("expected a value for '{}' in .param", name.text)));
        };
        // Fields up to the next `name=` make one expression (`.param p = agauss(0, 1, 1)`).
        let mut more = vec![t];
        let mut depth = 0_usize;
        while let Some(next) = f.peek() {
            let at_depth_zero = depth == 0 && (f.assign_ahead().is_some() || next.is_punct(','));
            if at_depth_zero {
                break;
            }
            if next.is_punct('(') {
                depth += 1;
            } else if next.is_punct(')') {
                depth = depth.saturating_sub(1);
            }
            more.push(next);
            f.next();
        }
        if more.len() > 1 {
            out.push(ParamAssign {
                name: name.text.to_string(),
                value: conditional::tokens_as_expression(f, &more)?,
            });
            continue;
        }
        // In `.param` a bare word is an expression already (`.param b=a*2`).
        let value = match f.value_of(&t, Unit::Other)? {
            Some(v) => v,
            None if t.kind == Kind::Word && !number::looks_numeric(t.text) => f.expression(&t)?,
            None => {
                return Err(f.error_at(
                    &t,
                    format!(
                        "expected a value for '{}' in .param, found '{}'",
                        name.text,
                        t.display()
                    ),
                ))
            }
        };
        out.push(ParamAssign {
            name: name.text.to_string(),
            value,
        });
    }
    if out.is_empty() {
        return Err(f.error_here("expected name=value after .param"));
    }
    Ok(out)
}

fn subckt(f: &mut Fields<'_, '_>) -> Result<SubcktDef, Diag> {
    let span = f.span();
    let name = f.word("expected a subcircuit name after .subckt (.subckt NAME ports… [p=v …])")?;
    let mut ports = Vec::new();
    while f.assign_ahead().is_none() {
        match f.peek() {
            Some(t) if t.is_keyword("params:") => {
                f.next();
                break;
            }
            Some(t) if t.is_word() => {
                f.next();
                ports.push(t.text.to_string());
            }
            Some(t) => {
                return Err(f.error_at(
                    &t,
                    format!("unexpected '{}' in .subckt {}", t.display(), name.text),
                ))
            }
            None => break,
        }
    }
    let owner = format!(".subckt {}", name.text);
    let mut params = Vec::new();
    loop {
        f.skip_commas();
        if f.at_end() {
            break;
        }
        params.push(f.assignment(&owner, Unit::Other)?);
    }
    Ok(SubcktDef {
        name: name.text.to_string(),
        ports,
        params,
        items: Vec::new(),
        span,
    })
}
