//! The simulated wheel controller: speaks the real serial protocol over a pseudo-terminal.
