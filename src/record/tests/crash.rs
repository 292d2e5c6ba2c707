//! What survives a writer killed or a file cut: every flushed chunk, then the truncation.

use super::*;

/// Length of the file after each flush, and every event written before it.
struct Flushed {
    len: u64,
    events: usize,
}

#[test]
fn a_killed_writer_leaves_every_flushed_chunk_readable() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    let mut written = Vec::new();
    let mut flushed = vec![Flushed { len: std::fs::metadata(&path).unwrap().len(), events: 0 }];
    for step in 0..3 {
        for e in step_events(step) {
            write(&mut rec, &e);
            written.push(e);
        }
        rec.flush().unwrap();
        let len = std::fs::metadata(&path).unwrap().len();
        flushed.push(Flushed { len, events: written.len() });
    }
    // More, not flushed: a SIGKILL now loses it.
    for e in step_events(3) {
        write(&mut rec, &e);
    }
    let killed = dir.path().join("copy.mcap");
    std::fs::copy(&path, &killed).unwrap();
    let (events, error) = read_all(&killed);
    assert_eq!(events, written);
    assert!(
        matches!(&error, Some(RecordError::Truncated { path, events: 15 }) if *path == killed),
        "{error:?}"
    );
    assert!(error.unwrap().to_string().contains("copy.mcap"));
    drop(rec); // writes the summary, without reporting errors

    // A file cut anywhere gives a prefix of the events, at least those of the complete
    // chunks before the cut, then ends cleanly with the truncation.
    let full = std::fs::read(&path).unwrap();
    let (all, error) = read_all(&path);
    assert!(error.is_none(), "{error:?}");
    assert_eq!(all.len(), written.len() + 5);
    let cut_path = dir.path().join("cut.mcap");
    // Every byte around the ends of the flushed chunks and of the data, a stride elsewhere.
    let mut cuts: Vec<usize> = (0..full.len()).step_by(41).collect();
    for end in flushed.iter().map(|f| f.len as usize).chain([full.len()]) {
        cuts.extend(end.saturating_sub(64)..(end + 64).min(full.len()));
    }
    cuts.sort_unstable();
    cuts.dedup();
    eprintln!("{} bytes, {} cuts", full.len(), cuts.len());
    for cut in cuts {
        std::fs::write(&cut_path, &full[..cut]).unwrap();
        let recording = match Recording::open(&cut_path) {
            Ok(r) => r,
            Err(RecordError::NotMcap { .. }) if cut < 8 => continue,
            Err(RecordError::NotDsloc { .. } | RecordError::Truncated { events: 0, .. })
                if cut < flushed[0].len as usize =>
            {
                continue
            }
            Err(e) => panic!("cut at {cut}: {e}"),
        };
        let mut events = Vec::new();
        let mut end = None;
        for item in recording.events() {
            match item {
                Ok(e) => events.push(e),
                Err(e) => {
                    assert!(end.is_none(), "cut at {cut}: an item after the error");
                    end = Some(e);
                }
            }
        }
        let complete = flushed.iter().filter(|f| f.len as usize <= cut).map(|f| f.events).max();
        assert!(events.len() >= complete.unwrap_or(0), "cut at {cut}: {} events", events.len());
        assert_eq!(events[..], all[..events.len()], "cut at {cut}");
        match end {
            Some(RecordError::Truncated { events: n, .. }) => assert_eq!(n as usize, events.len()),
            other => panic!("cut at {cut} of {}: {other:?}", full.len()),
        }
    }
}
