//! Strict JSON decoding of requests: an object where the wire types have a
//! struct, and nothing else.
//!
//! serde's derived structs also accept a sequence, so
//! `{"robot": {"trunk": [0.6, 36, 0.69, 0.5]}}` would pass as a trunk.
//! [`Strict`] is a deserializer over a parsed [`Value`] that refuses, at
//! every depth, anything but an object where a struct belongs, with
//! "invalid type: sequence, expected an object"; everything else is
//! `serde_json::Value`'s own decoding. Unknown fields stay refused by the
//! wire types' `deny_unknown_fields`.

use serde::de::{
    self, DeserializeSeed, IntoDeserializer, MapAccess, SeqAccess, Unexpected, Visitor,
};
use serde_json::{Map, Value};

/// A request value decoded strictly (see the module docs).
pub struct Strict(pub Value);

fn unexpected(v: &Value) -> Unexpected<'_> {
    match v {
        Value::Null => Unexpected::Unit,
        Value::Bool(b) => Unexpected::Bool(*b),
        Value::Number(n) => match (n.as_u64(), n.as_i64(), n.as_f64()) {
            (Some(u), _, _) => Unexpected::Unsigned(u),
            (_, Some(i), _) => Unexpected::Signed(i),
            (_, _, f) => Unexpected::Float(f.unwrap_or_default()),
        },
        Value::String(s) => Unexpected::Str(s),
        Value::Array(_) => Unexpected::Seq,
        Value::Object(_) => Unexpected::Map,
    }
}

struct Entries {
    iter: serde_json::map::IntoIter,
    value: Option<Value>,
}

impl<'de> MapAccess<'de> for Entries {
    type Error = serde_json::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Self::Error> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(k.into_deserializer()).map(Some)
            }
            None => Ok(None),
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> Result<V::Value, Self::Error> {
        let v = self
            .value
            .take()
            .ok_or_else(|| de::Error::custom("value before key"))?;
        seed.deserialize(Strict(v))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.iter.len())
    }
}

struct Elements(std::vec::IntoIter<Value>);

impl<'de> SeqAccess<'de> for Elements {
    type Error = serde_json::Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Self::Error> {
        self.0
            .next()
            .map(|v| seed.deserialize(Strict(v)))
            .transpose()
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

fn visit_object<'de, V: Visitor<'de>>(
    m: Map<String, Value>,
    visitor: V,
) -> Result<V::Value, serde_json::Error> {
    let mut entries = Entries {
        iter: m.into_iter(),
        value: None,
    };
    let out = visitor.visit_map(&mut entries)?;
    match entries.iter.len() {
        0 => Ok(out),
        n => Err(de::Error::invalid_length(n, &"fewer entries")),
    }
}

fn visit_array<'de, V: Visitor<'de>>(
    a: Vec<Value>,
    visitor: V,
) -> Result<V::Value, serde_json::Error> {
    let len = a.len();
    let mut elements = Elements(a.into_iter());
    let out = visitor.visit_seq(&mut elements)?;
    match elements.0.len() {
        0 => Ok(out),
        _ => Err(de::Error::invalid_length(len, &"fewer elements")),
    }
}

impl<'de> de::Deserializer<'de> for Strict {
    type Error = serde_json::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Object(m) => visit_object(m, visitor),
            Value::Array(a) => visit_array(a, visitor),
            scalar => de::Deserializer::deserialize_any(scalar, visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            v => visitor.visit_some(Strict(v)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        match self.0 {
            Value::Object(m) => visit_object(m, visitor),
            other => Err(de::Error::invalid_type(unexpected(&other), &"an object")),
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Self::Error> {
        de::Deserializer::deserialize_enum(self.0, name, variants, visitor)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map identifier
        ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Inner {
        a: f64,
        b: Option<[f64; 2]>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Outer {
        inner: Option<Inner>,
        list: Option<Vec<Inner>>,
    }

    fn decode(json: &str) -> Result<Outer, String> {
        let v: Value = serde_json::from_str(json).unwrap();
        Outer::deserialize(Strict(v)).map_err(|e| e.to_string())
    }

    #[test]
    fn objects_decode_as_before() {
        assert_eq!(
            decode(r#"{"inner": {"a": 1, "b": [2, 3.5]}, "list": [{"a": 4}]}"#),
            Ok(Outer {
                inner: Some(Inner {
                    a: 1.0,
                    b: Some([2.0, 3.5])
                }),
                list: Some(vec![Inner { a: 4.0, b: None }]),
            })
        );
        assert_eq!(
            decode(r#"{"inner": null}"#),
            Ok(Outer {
                inner: None,
                list: None
            })
        );
    }

    #[test]
    fn arrays_and_scalars_are_refused_where_an_object_belongs() {
        for json in [
            r#"{"inner": [1, null]}"#,
            r#"{"inner": 1}"#,
            r#"{"inner": "x"}"#,
            r#"{"list": [[1]]}"#,
            r#"[null, null]"#,
        ] {
            let e = decode(json).unwrap_err();
            assert!(e.contains("expected an object"), "{json}: {e}");
        }
        assert!(decode(r#"{"inner": {"a": 1, "c": 2}}"#)
            .unwrap_err()
            .contains("unknown field `c`"));
    }
}
