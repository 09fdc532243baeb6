//! The HTTP side of `vkwave serve` (axum): the page, the event stream of
//! frames, and the JSON requests, each checked before the render thread
//! sees it; a bad one is answered 4xx with `{"error": "..."}`.

use super::session::{Command, Push, Ready, Shared};
use super::settings::{CameraMove, Patch};
use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::http::{header, StatusCode};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::mpsc::Sender;
use std::sync::Arc;
use tokio_stream::wrappers::{BroadcastStream, WatchStream};
use tokio_stream::{Stream, StreamExt as _};

const PAGE: &str = include_str!("page.html");
const APP_JS: &str = include_str!("app.js");

#[derive(Clone)]
struct App {
    shared: Arc<Shared>,
    tx: Sender<Command>,
}

impl App {
    fn send(&self, c: Command) -> Result<(), Response> {
        self.tx
            .send(c)
            .map_err(|_| refuse(StatusCode::SERVICE_UNAVAILABLE, "the renderer has stopped"))
    }
}

/// A refusal: the status and `{"error": message}`.
fn refuse(status: StatusCode, message: &str) -> Response {
    (status, Json(serde_json::json!({ "error": message }))).into_response()
}

/// Parses a JSON body, or refuses it naming what is wrong.
fn parse<T: serde::de::DeserializeOwned>(body: &Bytes, what: &str) -> Result<T, Response> {
    serde_json::from_slice(body)
        .map_err(|e| refuse(StatusCode::BAD_REQUEST, &format!("{what}: {e}")))
}

/// Serves until Ctrl-C or SIGTERM; then tells the streams to end and
/// waits for the connections to close.
pub async fn serve(
    addr: SocketAddr,
    ready: &Ready,
    shared: Arc<Shared>,
    tx: Sender<Command>,
) -> anyhow::Result<()> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(|e| anyhow::anyhow!("cannot listen on {addr}: {e}"))?;
    let local = listener.local_addr()?;
    if !addr.ip().is_loopback() {
        eprintln!(
            "warning: listening on {} -- anyone who can reach this machine on that network can drive the renderer and read what it saves",
            addr.ip()
        );
    }
    let app = App {
        shared: Arc::clone(&shared),
        tx,
    };
    let router = Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route(
            "/app.js",
            get(|| async {
                (
                    [(header::CONTENT_TYPE, "text/javascript; charset=utf-8")],
                    APP_JS,
                )
            }),
        )
        .route("/events", get(events))
        .route("/api/state", get(state))
        .route("/api/camera", post(camera))
        .route("/api/settings", post(settings))
        .route("/api/save", post(save))
        .route("/download/{name}", get(download))
        .fallback(|| async { refuse(StatusCode::NOT_FOUND, "no such page") })
        .with_state(app.clone());
    eprintln!(
        "{}x{} of '{}' on {}",
        ready.width, ready.height, ready.scene, ready.device
    );
    let signalled = shutdown_signal()?;
    // The line a script or a test waits for.
    println!("serving http://{local}/");
    use std::io::Write as _;
    let _ = std::io::stdout().flush();
    let stop = {
        let shared = Arc::clone(&shared);
        let app = app.clone();
        async move {
            signalled.await;
            eprintln!("stopping");
            let _ = app.send(Command::Quit);
            let _ = shared.pushes.send(Push::Stop);
        }
    };
    axum::serve(listener, router)
        .with_graceful_shutdown(stop)
        .await
        .map_err(|e| anyhow::anyhow!("serving on {local}: {e}"))
}

/// Ctrl-C, or SIGTERM where there are signals. The handlers are
/// installed here, before the address is printed, so that a signal sent as
/// soon as the server says it is up is not lost (a process started in the
/// background of a shell inherits SIGINT ignored until then).
fn shutdown_signal() -> anyhow::Result<impl std::future::Future<Output = ()>> {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        let mut int = signal(SignalKind::interrupt())?;
        let mut term = signal(SignalKind::terminate())?;
        Ok(async move {
            tokio::select! {
                _ = int.recv() => {},
                _ = term.recv() => {},
            }
        })
    }
    #[cfg(not(unix))]
    Ok(async {
        let _ = tokio::signal::ctrl_c().await;
    })
}

/// Counts a connected page while its stream lives.
struct Client(Arc<Shared>);

impl Drop for Client {
    fn drop(&mut self) {
        self.0.clients.fetch_sub(1, Ordering::SeqCst);
    }
}

enum Msg {
    Frame(Arc<String>),
    Push(Push),
}

/// GET /events: the frames (the latest at once, then each new one) and
/// the status and error messages, until the server stops.
async fn events(State(app): State<App>) -> Sse<impl Stream<Item = Result<Event, Infallible>>> {
    app.shared.clients.fetch_add(1, Ordering::SeqCst);
    let client = Client(Arc::clone(&app.shared));
    let _ = app.send(Command::Wake);
    let frames = WatchStream::new(app.shared.frames.subscribe()).map(Msg::Frame);
    let pushes = BroadcastStream::new(app.shared.pushes.subscribe())
        // A page too slow to read them loses old messages, not the stream.
        .filter_map(|p| p.ok())
        .map(Msg::Push);
    let stream = frames
        .merge(pushes)
        .take_while(|m| !matches!(m, Msg::Push(Push::Stop)))
        .filter_map(move |m| {
            let _alive = &client;
            match m {
                Msg::Frame(f) if f.is_empty() => None,
                Msg::Frame(f) => Some(Event::default().event("frame").data(f.as_str())),
                Msg::Push(Push::Status(s)) => Some(Event::default().event("status").data(s)),
                Msg::Push(Push::Error(s)) => Some(Event::default().event("error").data(s)),
                Msg::Push(Push::Stop) => None,
            }
        })
        .map(Ok);
    Sse::new(stream).keep_alive(KeepAlive::default())
}

/// GET /api/state: settings, choices, camera and stats.
async fn state(State(app): State<App>) -> Response {
    let s = app.shared.state.borrow().clone();
    ([(header::CONTENT_TYPE, "application/json")], s.to_string()).into_response()
}

/// POST /api/camera: an orbit, pan, zoom, reset or explicit camera.
async fn camera(State(app): State<App>, body: Bytes) -> Response {
    let m: CameraMove = match parse(&body, "camera") {
        Ok(m) => m,
        Err(r) => return r,
    };
    if let Err(e) = m.check() {
        return refuse(StatusCode::BAD_REQUEST, &format!("camera: {e}"));
    }
    match app.send(Command::Camera(m)) {
        Ok(()) => StatusCode::NO_CONTENT.into_response(),
        Err(r) => r,
    }
}

/// POST /api/settings: any of the settings, checked against the scene.
async fn settings(State(app): State<App>, body: Bytes) -> Response {
    let p: Patch = match parse(&body, "settings") {
        Ok(p) => p,
        Err(r) => return r,
    };
    let next = {
        let mut k = app.shared.knobs.lock().unwrap_or_else(|e| e.into_inner());
        match p.apply_to(&k, &app.shared.choices) {
            Ok(n) => {
                *k = n.clone();
                n
            }
            Err(e) => return refuse(StatusCode::BAD_REQUEST, &e),
        }
    };
    match app.send(Command::Settings(next.clone())) {
        Ok(()) => Json(next).into_response(),
        Err(r) => r,
    }
}

/// POST /api/save: writes PNG and EXR on the server; answers their links.
async fn save(State(app): State<App>) -> Response {
    let (reply, answer) = tokio::sync::oneshot::channel();
    if let Err(r) = app.send(Command::Save(reply)) {
        return r;
    }
    match answer.await {
        Ok(Ok(names)) => {
            let files: Vec<_> = names
                .iter()
                .map(|n| serde_json::json!({ "name": n, "url": format!("/download/{n}") }))
                .collect();
            Json(serde_json::json!({ "files": files })).into_response()
        }
        Ok(Err(e)) => refuse(StatusCode::INTERNAL_SERVER_ERROR, &format!("save: {e}")),
        Err(_) => refuse(StatusCode::SERVICE_UNAVAILABLE, "the renderer has stopped"),
    }
}

/// GET /download/NAME: a file this server saved, and nothing else.
async fn download(State(app): State<App>, Path(name): Path<String>) -> Response {
    if name.contains('/') || name.contains('\\') || name.contains("..") || name.is_empty() {
        return refuse(
            StatusCode::BAD_REQUEST,
            &format!(
                "download: '{name}' is not a file name (only files this server saved are served)"
            ),
        );
    }
    let path = {
        let saved = app.shared.saved.lock().unwrap_or_else(|e| e.into_inner());
        saved
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, p)| p.clone())
    };
    let Some(path) = path else {
        return refuse(
            StatusCode::NOT_FOUND,
            &format!("download: this server saved no '{name}'"),
        );
    };
    match std::fs::read(&path) {
        Ok(bytes) => {
            let mime = if name.ends_with(".png") {
                "image/png"
            } else {
                "image/x-exr"
            };
            (
                [
                    (header::CONTENT_TYPE, mime.to_string()),
                    (
                        header::CONTENT_DISPOSITION,
                        format!("attachment; filename=\"{name}\""),
                    ),
                ],
                bytes,
            )
                .into_response()
        }
        Err(e) => refuse(
            StatusCode::GONE,
            &format!("download: {}: {e}", path.display()),
        ),
    }
}
