//! `GET /api/openapi.json` (gcs.md §1): the OpenAPI 3.1 document, generated from the code.
//!
//! Two sources, so that nothing is written twice:
//! - each handler's `#[utoipa::path]` names its body, its parameters and the answers only it
//!   gives, and the schemas come from the same request and response types the handler uses
//!   (a body type with `deny_unknown_fields` is `additionalProperties: false`);
//! - the answers of the layers in front of the handlers (authentication, same-origin check,
//!   JSON content type, body limit, rate limits, timeout) come from the route table itself
//!   ([`super::routes`]: each route's [`Access`] and [`BodyKind`]), applied by `Layers`.
//!
//! A test checks that the document lists every route and method of the router and nothing
//! else; schemathesis (`tests/station_schemathesis.rs`) checks the station against it.

use axum::extract::State;
use axum::http::{header, Method};
use axum::response::IntoResponse;
use pursuit_drone::mapping::{MAX_SIDE_PX, MIN_SIDE_PX};
use utoipa::openapi::header::HeaderBuilder;
use utoipa::openapi::path::{Operation, PathItem};
use utoipa::openapi::security::{ApiKey, ApiKeyValue, HttpAuthScheme, SecurityRequirement};
use utoipa::openapi::{Content, ObjectBuilder, Ref, ResponseBuilder, Type};
use utoipa::{Modify, OpenApi};

use super::{calibration, control, error, flight, map, recordings, session, status, target};
use super::{ui_config, video, ws, Access, AppState, BodyKind};

/// The document's paths and schemas, gathered from the handlers.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "Pursuit GCS station",
        description = "The ground station's REST API (gcs.md §1). State changes need a same-origin \
browser request with the session cookie, or `Authorization: Bearer <token>` without a browser \
Origin. Every error is `{\"error\", \"detail\"}`."
    ),
    paths(
        status::health,
        session::login,
        session::logout,
        serve,
        status::state,
        video::snapshot,
        video::mjpeg,
        ws::upgrade,
        map::png,
        flight::flight,
        control::text,
        control::key,
        control::move_by,
        control::goto,
        control::waypoints,
        control::autopilot,
        target::get,
        target::upload,
        target::delete,
        target::template_png,
        target::photo_jpg,
        ui_config::get,
        target::select,
        recordings::list,
        recordings::manifest,
        recordings::delete,
        recordings::file,
        calibration::start,
        calibration::sample,
        calibration::finish,
    ),
    components(schemas(error::ErrorBody)),
    modifiers(&Layers)
)]
pub struct ApiDoc;

/// `GET /api/openapi.json`.
#[utoipa::path(get, path = "/api/openapi.json", tag = "station",
    responses((status = 200, description = "This document", content_type = "application/json")))]
pub async fn serve(State(state): State<AppState>) -> impl IntoResponse {
    let doc = document(state.settings.map_max_px);
    ([(header::CONTENT_TYPE, "application/json")], doc)
}

/// The document as JSON for a station whose map side is capped at `map_max_px`.
pub fn document(map_max_px: u32) -> String {
    let mut doc = ApiDoc::openapi();
    limit_map_side(&mut doc, map_max_px);
    // Serialising a document of plain data cannot fail; an empty one would fail its tests.
    doc.to_pretty_json().unwrap_or_default()
}

/// `?size=` of the map: the renderer's range, capped by the station's configuration.
fn limit_map_side(doc: &mut utoipa::openapi::OpenApi, map_max_px: u32) {
    let max = map_max_px.min(MAX_SIDE_PX);
    let param = doc
        .paths
        .paths
        .get_mut("/api/map.png")
        .and_then(|item| item.get.as_mut())
        .and_then(|op| op.parameters.as_mut())
        .and_then(|params| params.iter_mut().find(|p| p.name == "size"));
    if let Some(param) = param {
        let side = ObjectBuilder::new()
            .schema_type(Type::Integer)
            .minimum(Some(MIN_SIDE_PX))
            .maximum(Some(max));
        param.schema = Some(side.into());
    }
}

/// Adds what the layers answer (gcs.md §5) to every operation, from the route table.
struct Layers;

impl Modify for Layers {
    fn modify(&self, doc: &mut utoipa::openapi::OpenApi) {
        let components = doc.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            utoipa::openapi::security::SecurityScheme::Http(utoipa::openapi::security::Http::new(
                HttpAuthScheme::Bearer,
            )),
        );
        components.add_security_scheme(
            "session",
            utoipa::openapi::security::SecurityScheme::ApiKey(ApiKey::Cookie(ApiKeyValue::new(
                crate::auth::SESSION_COOKIE,
            ))),
        );
        for route in super::routes() {
            let Some(item) = doc.paths.paths.get_mut(route.path) else {
                continue; // the route test names what is missing
            };
            if let Some(op) = operation(item, &route.method) {
                add_layer_answers(op, &route);
            }
        }
    }
}

fn operation<'a>(item: &'a mut PathItem, method: &Method) -> Option<&'a mut Operation> {
    match *method {
        Method::GET => item.get.as_mut(),
        Method::POST => item.post.as_mut(),
        Method::PUT => item.put.as_mut(),
        Method::DELETE => item.delete.as_mut(),
        _ => None,
    }
}

/// An error answer with the [`error::ErrorBody`] schema.
fn error_answer(description: &str) -> ResponseBuilder {
    ResponseBuilder::new().description(description).content(
        "application/json",
        Content::new(Some(Ref::from_schema_name("ErrorBody"))),
    )
}

/// [`error_answer`] with a `Retry-After` header (seconds).
fn retry_answer(description: &str) -> ResponseBuilder {
    let seconds = ObjectBuilder::new().schema_type(Type::Integer).build();
    let header = HeaderBuilder::new()
        .schema(seconds)
        .description(Some("Seconds after which a retry may succeed"));
    error_answer(description).header("Retry-After", header.build())
}

fn add_layer_answers(op: &mut Operation, route: &super::Route) {
    let access = route.access;
    let mut answers: Vec<(&str, ResponseBuilder)> = Vec::new();
    if access != Access::Public && access != Access::Login {
        answers.push((
            "401",
            error_answer("No valid bearer token or session cookie"),
        ));
        op.security = Some(vec![
            SecurityRequirement::new("bearer", Vec::<String>::new()),
            SecurityRequirement::new("session", Vec::<String>::new()),
        ]);
    }
    if route.changes_state() {
        answers.push((
            "403",
            error_answer("A browser request from another origin (origin.rs)"),
        ));
    }
    match route.body {
        BodyKind::Json => {
            answers.push(("400", error_answer("Not JSON, or JSON of the wrong shape")));
            answers.push(("413", error_answer("Body over the station's limit")));
            answers.push(("415", error_answer("Not `Content-Type: application/json`")));
        }
        BodyKind::Multipart => {
            answers.push((
                "400",
                error_answer("Not a multipart body with a photo part"),
            ));
            answers.push(("413", error_answer("Photo over `upload.max_bytes`")));
        }
        BodyKind::None => {}
    }
    match access {
        Access::Login | Access::Command | Access::Control => {
            answers.push((
                "429",
                retry_answer("Over the rate limit (never land-now or emergency)"),
            ));
        }
        Access::Public | Access::Read | Access::Stream => {}
    }
    if access != Access::Stream {
        answers.push((
            "408",
            error_answer("The request took longer than the timeout"),
        ));
    }
    for (status, answer) in answers {
        op.responses
            .responses
            .entry(status.to_owned())
            .or_insert_with(|| answer.build().into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_route_and_method_is_documented_and_nothing_else() {
        let doc: serde_json::Value = serde_json::from_str(&document(1024)).expect("JSON");
        let paths = doc["paths"].as_object().expect("paths");
        let mut documented: Vec<(String, String)> = paths
            .iter()
            .flat_map(|(path, item)| {
                let item = item.as_object().expect("path item");
                item.keys()
                    .filter(|k| ["get", "put", "post", "delete", "patch"].contains(&k.as_str()))
                    .map(|k| (k.to_uppercase(), path.clone()))
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut routed: Vec<(String, String)> = super::super::routes()
            .into_iter()
            .map(|r| (r.method.to_string(), r.path.to_owned()))
            .collect();
        documented.sort();
        routed.sort();
        assert_eq!(documented, routed);
    }

    #[test]
    fn bodies_refuse_unknown_fields() {
        let doc: serde_json::Value = serde_json::from_str(&document(1024)).expect("JSON");
        let schemas = &doc["components"]["schemas"];
        for name in [
            "KeyBody",
            "MoveBody",
            "GotoBody",
            "AutopilotBody",
            "SelectBody",
        ] {
            assert_eq!(
                schemas[name]["additionalProperties"],
                serde_json::json!(false),
                "{name}"
            );
        }
    }
}
