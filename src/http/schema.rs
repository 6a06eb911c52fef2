//! What the derives cannot say in the OpenAPI document: the `solver` member's tagged
//! union (its common settings and each algorithm's parameters, split by hand in the core
//! so that a foreign parameter is named as such), and the numeric bounds, which come
//! from the validation constants ([`crate::validation::Documented`]) rather than being
//! written a second time in attributes.

use crate::solve::{
    Algorithm, BasRequest, DlsRequest, FireflyRequest, GaRequest, PsoRequest, QpsoRequest,
    SolverCommon, SolverRequest,
};
use crate::validation::{Bound, Documented, Limits};
use std::borrow::Cow;
use utoipa::openapi::schema::{
    AdditionalProperties, ArrayItems, Discriminator, Object, ObjectBuilder, OneOfBuilder, Schema,
    Type,
};
use utoipa::openapi::{OpenApi, RefOr};
use utoipa::{PartialSchema, ToSchema};

/// The object schema of a derived struct.
fn object_of<T: PartialSchema>() -> Object {
    match T::schema() {
        RefOr::T(Schema::Object(o)) => o,
        _ => Object::new(),
    }
}

/// One algorithm's branch of the `solver` union: `algorithm`, the common settings and the
/// algorithm's own parameters, nothing else, with their documented bounds.
fn branch(algorithm: Algorithm, own: Object, own_name: &str) -> Schema {
    let mut b = ObjectBuilder::new()
        .schema_type(Type::Object)
        .description(Some(format!(
            "Solver settings for `{algorithm}`; absent settings take their defaults."
        )))
        .property(
            "algorithm",
            ObjectBuilder::new()
                .schema_type(Type::String)
                .enum_values(Some([algorithm.name()])),
        )
        .additional_properties(Some(AdditionalProperties::<Schema>::FreeForm(false)));
    if algorithm != Algorithm::Bas {
        b = b.required("algorithm");
    }
    for (name, schema) in object_of::<SolverCommon>()
        .properties
        .into_iter()
        .chain(own.properties)
    {
        b = b.property(name, schema);
    }
    let mut object = b.build();
    let bounds = crate::task::documented_bounds(&Limits::default());
    for d in bounds
        .iter()
        .filter(|d| d.schema == "SolverCommon" || d.schema == own_name)
    {
        apply(&mut object, d);
    }
    Schema::Object(object)
}

/// The component name of an algorithm's branch (`BasSolver`, …).
fn branch_name(algorithm: Algorithm) -> String {
    let name = algorithm.name();
    let mut chars = name.chars();
    let head: String = chars
        .next()
        .map(|c| c.to_ascii_uppercase())
        .into_iter()
        .collect();
    format!("{head}{}Solver", chars.as_str())
}

/// An algorithm's own parameters: their schema and its name.
fn own_parameters(algorithm: Algorithm) -> (Object, Cow<'static, str>) {
    fn of<T: ToSchema>() -> (Object, Cow<'static, str>) {
        (object_of::<T>(), T::name())
    }
    match algorithm {
        Algorithm::Bas => of::<BasRequest>(),
        Algorithm::Dls => of::<DlsRequest>(),
        Algorithm::Ga => of::<GaRequest>(),
        Algorithm::Pso => of::<PsoRequest>(),
        Algorithm::Firefly => of::<FireflyRequest>(),
        Algorithm::Qpso => of::<QpsoRequest>(),
    }
}

impl PartialSchema for SolverRequest {
    fn schema() -> RefOr<Schema> {
        let mut discriminator = Discriminator::new("algorithm");
        let mut one_of = OneOfBuilder::new().description(Some(
            "Which solver, its seed and parameters. `algorithm` selects the branch (`bas` when \
             absent); parameters of another algorithm are refused.",
        ));
        for a in Algorithm::ALL {
            let reference = format!("#/components/schemas/{}", branch_name(a));
            discriminator
                .mapping
                .insert(a.name().to_owned(), reference.clone());
            one_of = one_of.item(RefOr::Ref(utoipa::openapi::Ref::new(reference)));
        }
        RefOr::T(Schema::OneOf(
            one_of.discriminator(Some(discriminator)).build(),
        ))
    }
}

impl ToSchema for SolverRequest {
    fn name() -> Cow<'static, str> {
        Cow::Borrowed("SolverRequest")
    }

    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        for a in Algorithm::ALL {
            let (own, name) = own_parameters(a);
            schemas.push((branch_name(a), RefOr::T(branch(a, own, &name))));
        }
        // The schemas the parameter structs refer to (BAS's `directions`).
        BasRequest::schemas(schemas);
    }
}

/// Writes every documented bound into the document; returns the ones whose schema or
/// property it could not find (a test keeps this empty).
pub fn apply_bounds(doc: &mut OpenApi, bounds: &[Documented]) -> Vec<Documented> {
    let mut missed = Vec::new();
    let Some(components) = doc.components.as_mut() else {
        return bounds.to_vec();
    };
    for d in bounds {
        let applied = match components.schemas.get_mut(d.schema) {
            Some(RefOr::T(Schema::Object(o))) => apply(o, d),
            // The solver's parameter structs are inlined into its branches, which apply
            // their own bounds.
            None => is_solver_part(d.schema),
            _ => false,
        };
        if !applied {
            missed.push(*d);
        }
    }
    missed
}

/// Whether `schema` is one of the structs the `solver` branches inline.
fn is_solver_part(schema: &str) -> bool {
    schema == SolverCommon::name()
        || Algorithm::ALL
            .iter()
            .any(|&a| own_parameters(a).1 == schema)
}

/// Applies `d` to its property of `object` (to the items of an array property when the
/// property ends in `[]`, to the array itself for a length); false when there is no such
/// property.
fn apply(object: &mut Object, d: &Documented) -> bool {
    if let Bound::Length(n) = d.bound {
        return match object.properties.get_mut(d.property) {
            Some(RefOr::T(Schema::Array(a))) => {
                a.min_items = Some(n);
                a.max_items = Some(n);
                true
            }
            _ => false,
        };
    }
    let (property, items) = match d.property.strip_suffix("[]") {
        Some(p) => (p, true),
        None => (d.property, false),
    };
    let target = match (object.properties.get_mut(property), items) {
        (Some(RefOr::T(Schema::Object(o))), false) => Some(o),
        (Some(RefOr::T(Schema::Array(a))), true) => match &mut a.items {
            ArrayItems::RefOrSchema(s) => match s.as_mut() {
                RefOr::T(Schema::Object(o)) => Some(o),
                _ => None,
            },
            ArrayItems::False => None,
        },
        _ => None,
    };
    match target {
        Some(o) => {
            bound(o, d.bound);
            true
        }
        None => false,
    }
}

/// Sets the bound's ends on a number schema (an infinite end is left out).
fn bound(o: &mut Object, b: Bound) {
    use utoipa::Number;
    match b {
        Bound::Number(r) => {
            let lo = r.lo.is_finite().then_some(Number::Float(r.lo));
            if r.lo_open {
                o.exclusive_minimum = lo;
            } else {
                o.minimum = lo;
            }
            o.maximum = r.hi.is_finite().then_some(Number::Float(r.hi));
        }
        Bound::Count(c) => {
            o.minimum = Some(Number::UInt(c.lo as usize));
            o.maximum = Some(Number::UInt(c.hi as usize));
        }
        // Lengths are set on the array itself, in `apply`.
        Bound::Length(_) => {}
    }
}

/// serde's internally tagged enums derive as a `oneOf` whose branches are either
/// `allOf: [{$ref: X}, {tag: enum [name]}]` (a newtype variant) or an inline object with
/// the tag among its properties (a struct variant). With `X` closed
/// (`additionalProperties: false`, from `deny_unknown_fields`) no value can match the
/// first kind: the tag is an unknown member of `X`; and client generators refuse both
/// `allOf` inside a union and a `discriminator` over inline schemas. So the tag goes into
/// each newtype variant's own schema (a required one-value enum), each inline variant
/// becomes a component of its own (`<Union><Value>`, as `EventSetpoints`), and the union
/// becomes a plain `oneOf` of references with a `discriminator`, which JSON Schema
/// validators and client generators both read.
pub fn tag_unions(doc: &mut OpenApi) {
    let Some(components) = doc.components.as_mut() else {
        return;
    };
    let Ok(serde_json::Value::Object(mut schemas)) = serde_json::to_value(&components.schemas)
    else {
        return;
    };
    let names: Vec<String> = schemas.keys().cloned().collect();
    for name in names {
        let Some(branches) = schemas[&name]["oneOf"].as_array().and_then(|b| tagged(b)) else {
            continue;
        };
        let mut mapping = serde_json::Map::new();
        let mut refs = Vec::new();
        let tag = branches[0].tag.clone();
        for branch in branches {
            let target = match branch.variant {
                Variant::Reference(target) => {
                    if let Some(variant) = schemas.get_mut(&target).and_then(|v| v.as_object_mut())
                    {
                        add_tag(variant, &tag, &branch.value);
                    }
                    target
                }
                Variant::Inline(schema) => {
                    let target = format!("{name}{}", pascal(&branch.value));
                    schemas.insert(target.clone(), schema);
                    target
                }
            };
            let reference = format!("#/components/schemas/{target}");
            mapping.insert(branch.value, serde_json::json!(reference));
            refs.push(serde_json::json!({ "$ref": reference }));
        }
        let union = &mut schemas[&name];
        union["oneOf"] = serde_json::Value::Array(refs);
        union["discriminator"] = serde_json::json!({ "propertyName": tag, "mapping": mapping });
    }
    if let Ok(typed) = serde_json::from_value(serde_json::Value::Object(schemas)) {
        components.schemas = typed;
    }
}

/// One branch of a tagged union: its tag, the tag's value, and the variant's schema.
struct Branch {
    tag: String,
    value: String,
    variant: Variant,
}

enum Variant {
    /// A newtype variant: the component it wraps.
    Reference(String),
    /// A struct variant: its object schema, the tag included.
    Inline(serde_json::Value),
}

/// Makes `tag: value` a required member of an object schema.
fn add_tag(variant: &mut serde_json::Map<String, serde_json::Value>, tag: &str, value: &str) {
    let properties = variant
        .entry("properties")
        .or_insert_with(|| serde_json::json!({}));
    properties[tag] = serde_json::json!({ "type": "string", "enum": [value] });
    let required = variant
        .entry("required")
        .or_insert_with(|| serde_json::json!([]));
    if let Some(list) = required.as_array_mut()
        && !list.iter().any(|r| r == tag)
    {
        list.insert(0, serde_json::json!(tag));
    }
}

/// `rest_to_rest` → `RestToRest`.
fn pascal(value: &str) -> String {
    value
        .split(['_', '-'])
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|h| h.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// The single string a one-value enum schema allows.
fn only_value(schema: &serde_json::Value) -> Option<String> {
    let values = schema["enum"].as_array().filter(|e| e.len() == 1)?;
    Some(values[0].as_str()?.to_owned())
}

/// Every branch of a union, if each is a tagged variant with one tag name throughout.
fn tagged(branches: &[serde_json::Value]) -> Option<Vec<Branch>> {
    let inline_tags = |b: &serde_json::Value| -> Vec<String> {
        b["properties"]
            .as_object()
            .map(|p| {
                p.iter()
                    .filter(|(_, s)| only_value(s).is_some())
                    .map(|(k, _)| k.clone())
                    .collect()
            })
            .unwrap_or_default()
    };
    // The tag of a newtype variant is the only member of its second part; of a union of
    // struct variants, the one one-value member every branch has.
    let tag = branches.iter().find_map(|b| {
        let parts = b["allOf"].as_array()?;
        let properties = parts.get(1)?["properties"].as_object()?;
        (properties.len() == 1).then(|| properties.keys().next().cloned())?
    });
    let tag = tag.or_else(|| {
        let first = inline_tags(branches.first()?);
        first
            .into_iter()
            .find(|t| branches.iter().all(|b| inline_tags(b).contains(t)))
    })?;
    branches
        .iter()
        .map(|b| match b["allOf"].as_array() {
            Some(parts) if parts.len() == 2 => {
                let reference = parts[0]["$ref"].as_str()?;
                let value = only_value(&parts[1]["properties"][tag.as_str()])?;
                let target = reference.strip_prefix("#/components/schemas/")?.to_owned();
                Some(Branch {
                    tag: tag.clone(),
                    value,
                    variant: Variant::Reference(target),
                })
            }
            Some(_) => None,
            None => Some(Branch {
                tag: tag.clone(),
                value: only_value(&b["properties"][tag.as_str()])?,
                variant: Variant::Inline(b.clone()),
            }),
        })
        .collect()
}
