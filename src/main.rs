use std::process::ExitCode;

fn main() -> ExitCode {
    match loadercal::run(std::env::args_os()) {
        Ok(code) => code,
        Err(err) => {
            // A closed pipe (e.g. `| head`) is not an error.
            if let Some(io) = err.root_cause().downcast_ref::<std::io::Error>()
                && io.kind() == std::io::ErrorKind::BrokenPipe
            {
                return ExitCode::SUCCESS;
            }
            eprintln!("loadercal: {err:#}");
            ExitCode::from(2)
        }
    }
}
