//! Standard output that a closed pipe does not break: `tophammer run ... | head` or a reader
//! that goes away must not panic the run (Rust's `println!` panics on a write error, and a Rust
//! program ignores `SIGPIPE`, so every write to a closed pipe is an error). The lines after the
//! pipe closed are dropped; the command goes on and writes its results folder as ever. Any other
//! error writing standard output is reported on standard error.

use std::fmt;
use std::io::{ErrorKind, Write};

/// Writes `args` (and a newline with `newline`) to standard output, ignoring a closed pipe.
pub fn write(args: fmt::Arguments<'_>, newline: bool) {
    let mut out = std::io::stdout().lock();
    let result = out
        .write_fmt(args)
        .and_then(|()| {
            if newline {
                out.write_all(b"\n")
            } else {
                Ok(())
            }
        })
        .and_then(|()| out.flush());
    if let Err(e) = result {
        if e.kind() != ErrorKind::BrokenPipe {
            eprintln!("tophammer: writing to standard output: {e}");
        }
    }
}

/// `println!` through [`write`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::console::write(format_args!($($arg)*), true)
    };
}

/// `print!` through [`write`].
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::console::write(format_args!($($arg)*), false)
    };
}
