//! The wheel protocol encoder/parser and line assembler: examples and properties. The
//! properties of bad input run the serial lines' share of the fuzz cases (issue 17: 10^5 in
//! all, `DSLOC_FUZZ_CASES`; tests/support/fuzz/mod.rs).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

#[path = "../../tests/integration/support/fuzz/mod.rs"]
mod fuzz;

use dsloc_hal::serial::line::LineAssembler;
use dsloc_hal::serial::protocol::*;
use proptest::prelude::*;
use proptest::sample::Index;

#[test]
fn checksum_and_framing_follow_the_spec() {
    assert_eq!(encode_command(7, &Command::Heartbeat), "$7,HB*11\r\n");
    assert_eq!(encode_command(41, &Command::Translate { mm: 450.0 }), frame_line("41,TR,450.0"));
    assert_eq!(encode_command(2, &Command::Rotate { rad: -0.34906 }), frame_line("2,RO,-0.3491"));
    assert_eq!(encode_command(3, &Command::Laser { on: true }), frame_line("3,LA,1"));
    assert_eq!(parse_command(b"$7,HB*11\r\n"), Ok((7, Command::Heartbeat)));
    assert_eq!(parse_command(b"$7,HB*11"), Ok((7, Command::Heartbeat)));
}

#[test]
fn each_error_is_named() {
    use ProtocolError::*;
    assert_eq!(parse_command(b"$7,HB*17"), Err(BadChecksum { expected: 0x11, found: 0x17 }));
    assert!(matches!(parse_command(b"$7,HB*1"), Err(Truncated)));
    assert!(matches!(parse_command(b"$7,HB"), Err(Truncated)));
    assert!(matches!(parse_command(b"7,HB*16"), Err(Syntax { .. })));
    assert!(matches!(parse_command(b"$7,HB*1a"), Err(Syntax { .. })));
    assert!(matches!(parse_command(b"$7,H\xc3B*16"), Err(NonAscii { position: 4 })));
    let long = frame_line(&format!("1,ER,X,{}", "a".repeat(80)));
    assert!(matches!(parse_reply(long.as_bytes()), Err(Oversized { .. })));
    assert!(matches!(parse_command(frame_line("1,XX").as_bytes()), Err(UnknownCommand { .. })));
    for bad in ["1,TR,NaN", "1,TR,inf", "1,TR,1e3", "1,TR,+5.0", "1,TR,", "1,TR,5.", "1,RO,.5"] {
        assert!(
            matches!(parse_command(frame_line(bad).as_bytes()), Err(BadNumber { .. })),
            "{bad}"
        );
    }
    assert!(matches!(
        parse_command(frame_line("99999999999,HB").as_bytes()),
        Err(BadNumber { field: "seq" })
    ));
    assert!(matches!(parse_command(frame_line("1,TR").as_bytes()), Err(Syntax { .. })));
    assert!(matches!(parse_command(frame_line("1,HB,1").as_bytes()), Err(Syntax { .. })));
    assert!(matches!(parse_reply(frame_line("1,DN,1.0,2.0,0.1").as_bytes()), Err(Syntax { .. })));
    assert!(matches!(parse_reply(frame_line("1,SS,SLEEPING,5").as_bytes()), Err(Syntax { .. })));
}

#[test]
fn replies_parse_with_free_text() {
    let r = parse_reply(frame_line("5,ER,RANGE,too far, really").as_bytes());
    assert_eq!(
        r,
        Ok(Reply {
            seq: 5,
            body: ReplyBody::Error { code: "RANGE".into(), text: "too far, really".into() }
        })
    );
    let r = parse_reply(frame_line("6,SS,FAULT,123,left motor: overcurrent").as_bytes());
    let body = ReplyBody::Status {
        state: StateWord::Fault,
        t_us: 123,
        detail: "left motor: overcurrent".into(),
    };
    assert_eq!(r, Ok(Reply { seq: 6, body }));
    // Free text is cleaned and cut so the line still fits.
    let line = encode_reply(&Reply {
        seq: u32::MAX,
        body: ReplyBody::Error {
            code: "FAULT".into(),
            text: format!("$*\u{e9}{}", "x".repeat(200)),
        },
    });
    assert!(line.len() <= MAX_LINE, "{}", line.len());
    assert!(parse_reply(line.as_bytes()).is_ok(), "{line}");
}

fn command() -> impl Strategy<Value = Command> {
    prop_oneof![
        (-2000.0..2000.0f64).prop_map(|mm| Command::Translate { mm }),
        (-3.2..3.2f64).prop_map(|rad| Command::Rotate { rad }),
        Just(Command::Stop),
        Just(Command::Odometry),
        Just(Command::Heartbeat),
        any::<bool>().prop_map(|on| Command::Laser { on }),
        Just(Command::Status),
    ]
}

fn odo() -> impl Strategy<Value = OdoFields> {
    (-1e9..1e9f64, -1e9..1e9f64, -10.0..10.0f64, any::<u64>())
        .prop_map(|(z_mm, y_mm, theta_rad, t_us)| OdoFields { z_mm, y_mm, theta_rad, t_us })
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// A valid line: a command or a reply, as encoded.
fn valid_line() -> impl Strategy<Value = String> {
    let reply = (any::<u32>(), odo(), 0..4u8, any::<u64>(), "[ -~]{0,30}").prop_map(
        |(seq, o, kind, t_us, text)| {
            let body = match kind {
                0 => ReplyBody::Done(o),
                1 => ReplyBody::Odometry(o),
                2 => ReplyBody::Status { state: StateWord::Fault, t_us, detail: text },
                _ => ReplyBody::Error { code: "RANGE".into(), text },
            };
            encode_reply(&Reply { seq, body })
        },
    );
    prop_oneof![(any::<u32>(), command()).prop_map(|(seq, c)| encode_command(seq, &c)), reply]
}

proptest! {
    #![proptest_config(fuzz::config("serial_protocol", 0.2))]

    /// One byte of a valid line changed, wherever it is (`$`, payload, checksum, CR LF): the
    /// XOR checksum and the framing refuse it, as both a command and a reply.
    #[test]
    fn a_changed_byte_is_always_refused(line in valid_line(), at in any::<Index>(), to in any::<u8>()) {
        let mut bytes = line.clone().into_bytes();
        let k = at.index(bytes.len());
        prop_assume!(bytes[k] != to);
        bytes[k] = to;
        prop_assert!(parse_command(&bytes).is_err(), "{:?}", String::from_utf8_lossy(&bytes));
        prop_assert!(parse_reply(&bytes).is_err(), "{:?}", String::from_utf8_lossy(&bytes));
    }

    /// A stream of valid lines with bytes edited from some point on: every line that ended
    /// before the damage comes out of the assembler as sent, and parses.
    #[test]
    fn lines_before_the_damage_come_through(
        lines in proptest::collection::vec(valid_line(), 1..8),
        edits in fuzz::edits(4),
        chunk in 1..40usize,
    ) {
        let stream: String = lines.concat();
        let (bytes, first) = fuzz::apply(stream.as_bytes(), &edits);
        let mut a = LineAssembler::new();
        let mut out = Vec::new();
        for piece in bytes.chunks(chunk) {
            a.push(piece, &mut out);
        }
        let mut end = 0;
        for (i, line) in lines.iter().enumerate() {
            end += line.len();
            if end > first {
                break;
            }
            let got = out.get(i).cloned().unwrap_or(Err(ProtocolError::Truncated));
            prop_assert_eq!(got.as_deref(), Ok(line.trim_end().as_bytes()), "line {}", i);
            prop_assert!(parse_command(line.as_bytes()).is_ok() || parse_reply(line.as_bytes()).is_ok());
        }
    }
}

proptest! {
    #![proptest_config(fuzz::config("serial_protocol", 0.3))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let _ = parse_reply(&bytes);
        let _ = parse_command(&bytes);
        let mut a = LineAssembler::new();
        let mut out = Vec::new();
        a.push(&bytes, &mut out);
        for line in out.into_iter().flatten() {
            prop_assert!(line.len() < MAX_LINE);
            let _ = parse_reply(&line);
        }
    }

}

proptest! {
    #![proptest_config(fuzz::config("serial_protocol", 0.2))]

    #[test]
    fn near_valid_lines_never_panic(payload in "[0-9A-Z,.\\-]{0,40}", sum in "[0-9A-Fa-f*]{0,3}") {
        let line = format!("${payload}*{sum}\r\n");
        let _ = parse_reply(line.as_bytes());
        let _ = parse_command(line.as_bytes());
        let _ = parse_reply(frame_line(&payload).as_bytes());
        let _ = parse_command(frame_line(&payload).as_bytes());
    }

}

proptest! {
    #![proptest_config(fuzz::config("serial_protocol", 0.05))]

    #[test]
    fn commands_round_trip(seq in any::<u32>(), cmd in command()) {
        let line = encode_command(seq, &cmd);
        prop_assert!(line.len() <= MAX_LINE);
        let (s, back) = parse_command(line.as_bytes()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(s, seq);
        match (cmd, back) {
            (Command::Translate { mm: a }, Command::Translate { mm: b }) => prop_assert!(close(a, b, 0.05 + 1e-9)),
            (Command::Rotate { rad: a }, Command::Rotate { rad: b }) => prop_assert!(close(a, b, 0.00005 + 1e-12)),
            (a, b) => prop_assert_eq!(a, b),
        }
    }

    #[test]
    fn replies_round_trip(seq in any::<u32>(), o in odo(), kind in 0..4u8, t_us in any::<u64>()) {
        let body = match kind {
            0 => ReplyBody::Done(o),
            1 => ReplyBody::Odometry(o),
            2 => ReplyBody::Status { state: StateWord::Watchdog, t_us, detail: String::new() },
            _ => ReplyBody::Accepted,
        };
        let line = encode_reply(&Reply { seq, body: body.clone() });
        prop_assert!(line.len() <= MAX_LINE);
        let back = parse_reply(line.as_bytes()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(back.seq, seq);
        match (body, back.body) {
            (ReplyBody::Done(a), ReplyBody::Done(b)) | (ReplyBody::Odometry(a), ReplyBody::Odometry(b)) => {
                prop_assert!(close(a.z_mm, b.z_mm, 0.05 + 1e-6) && close(a.y_mm, b.y_mm, 0.05 + 1e-6));
                prop_assert!(close(a.theta_rad, b.theta_rad, 0.00005 + 1e-12) && a.t_us == b.t_us);
            }
            (a, b) => prop_assert_eq!(a, b),
        }
    }

    #[test]
    fn split_stream_reassembles(cmds in proptest::collection::vec((any::<u32>(), command()), 1..10), cut in 1..20usize) {
        let stream: String = cmds.iter().map(|(s, c)| encode_command(*s, c)).collect();
        let mut a = LineAssembler::new();
        let mut out = Vec::new();
        for chunk in stream.as_bytes().chunks(cut) {
            a.push(chunk, &mut out);
        }
        prop_assert_eq!(out.len(), cmds.len());
        for (item, (seq, _)) in out.iter().zip(&cmds) {
            let line = item.as_ref().map_err(|e| TestCaseError::fail(e.to_string()))?;
            let (s, _) = parse_command(line).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(s, *seq);
        }
    }
}
