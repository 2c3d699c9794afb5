//! What every long-running SkillChain program (the oracle daemon, the robot DApps, the stand-in
//! provider) does alike at its edges: structured logs and a termination signal.

use crate::follow::Shutdown;

/// Logs to stderr, as text or as JSON lines (with the current span's fields, such as the request
/// id), filtered by `RUST_LOG` (default `info`).
pub fn init_logs(json: bool) {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    // Colours only on a terminal: logs that go to files stay plain text.
    let ansi = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(ansi)
        .with_writer(std::io::stderr);
    if json {
        builder
            .json()
            .with_current_span(true)
            .with_span_list(false)
            .init();
    } else {
        builder.init();
    }
}

/// Resolves on SIGTERM or Ctrl-C.
pub async fn terminated() {
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .expect("a SIGTERM handler can be installed");
    tokio::select! {
        _ = term.recv() => {}
        _ = tokio::signal::ctrl_c() => {}
    }
}

/// A [`Shutdown`] that turns true on SIGTERM or Ctrl-C, logging `then` (what the program does
/// now), and the task that waits for the signal: abort it when the program ends first.
pub fn shutdown_on_termination(then: &'static str) -> (Shutdown, tokio::task::JoinHandle<()>) {
    let (stop, shutdown) = tokio::sync::watch::channel(false);
    let signals = tokio::spawn(async move {
        terminated().await;
        tracing::info!("termination requested; {then}");
        let _ = stop.send(true);
    });
    (shutdown, signals)
}
