//! The move grammar of the configuration (`[daemon.route] moves`) and the command line
//! (`--moves`): `T<mm>` translates, `R<degrees>` rotates (counter-clockwise positive). Below
//! both `config` and `daemon`, which read it.

use dsloc_hal::Move;

/// A move written as "T<mm>" or "R<degrees>".
pub fn parse_move(s: &str) -> Result<Move, String> {
    let s = s.trim();
    let value = |rest: &str| {
        rest.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("move {s:?}: expected T<mm> or R<degrees>, e.g. T500 or R-30"))
    };
    match s.split_at_checked(1) {
        Some(("T", rest)) => Ok(Move::Translate { mm: value(rest)? }),
        Some(("R", rest)) => Ok(Move::Rotate { rad: value(rest)?.to_radians() }),
        _ => Err(format!("move {s:?}: expected T<mm> or R<degrees>, e.g. T500 or R-30")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn translations_and_rotations() {
        assert_eq!(parse_move(" T500 "), Ok(Move::Translate { mm: 500.0 }));
        assert_eq!(parse_move("R-30"), Ok(Move::Rotate { rad: (-30.0f64).to_radians() }));
    }

    #[test]
    fn anything_else_is_refused_with_the_grammar() {
        for bad in ["", "T", "X5", "Tinf", "R1e999", "t500"] {
            let e = parse_move(bad).unwrap_err();
            assert!(e.ends_with("expected T<mm> or R<degrees>, e.g. T500 or R-30"), "{bad}: {e}");
        }
    }
}
