//! Any serde value as a tree, and back: the structure-aware fuzz tests turn a decoded state
//! into a [`Value`], change one node (a length, an index, a number, a variant) and rebuild the
//! state from the tree with the type's own `Deserialize`, so every private field of the model
//! state can be reached without the model exposing it.
//!
//! Structs keep their field names (for messages); enums keep their variant index. The
//! deserializer is not self-describing beyond what serde's derives need: sequences, tuples and
//! structs are all read as sequences, enums by variant index.
#![allow(dead_code)]

use std::fmt;

use serde::de::{self, DeserializeSeed, IntoDeserializer, Visitor};
use serde::ser::{self, Serialize};

/// One node of a serialised value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    I64(i64),
    U64(u64),
    I128(i128),
    U128(u128),
    F32(f32),
    F64(f64),
    Char(char),
    Str(String),
    Bytes(Vec<u8>),
    Unit,
    Option(Option<Box<Value>>),
    Newtype(Box<Value>),
    /// Sequences, tuples, tuple structs, arrays.
    Seq(Vec<Value>),
    Map(Vec<(Value, Value)>),
    Struct(Vec<(&'static str, Value)>),
    Variant {
        index: u32,
        name: &'static str,
        body: Body,
    },
}

/// What an enum variant carries.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    Unit,
    Newtype(Box<Value>),
    Tuple(Vec<Value>),
    Struct(Vec<(&'static str, Value)>),
}

#[derive(Debug)]
pub struct Error(String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

impl ser::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

impl de::Error for Error {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Error(msg.to_string())
    }
}

/// The tree of `v`.
pub fn to_value<T: Serialize + ?Sized>(v: &T) -> Result<Value, Error> {
    v.serialize(ValueSerializer)
}

/// Rebuilds a `T` from a tree.
pub fn from_value<T: de::DeserializeOwned>(v: Value) -> Result<T, Error> {
    T::deserialize(v)
}

// ---- paths: every node of a tree, addressed by child positions ----------------------------

impl Value {
    /// The children of this node, in order.
    pub fn children_mut(&mut self) -> Vec<&mut Value> {
        match self {
            Value::Option(Some(b)) | Value::Newtype(b) => vec![&mut **b],
            Value::Seq(v) => v.iter_mut().collect(),
            Value::Map(v) => v.iter_mut().flat_map(|(k, x)| [k, x]).collect(),
            Value::Struct(f) => f.iter_mut().map(|(_, x)| x).collect(),
            Value::Variant { body, .. } => match body {
                Body::Unit => vec![],
                Body::Newtype(b) => vec![&mut **b],
                Body::Tuple(v) => v.iter_mut().collect(),
                Body::Struct(f) => f.iter_mut().map(|(_, x)| x).collect(),
            },
            _ => vec![],
        }
    }

    /// The node at `path`, if the tree has one there.
    pub fn get(&self, path: &[usize]) -> Option<&Value> {
        match path.split_first() {
            None => Some(self),
            Some((&i, rest)) => {
                let child = match self {
                    Value::Option(Some(b)) | Value::Newtype(b) => (i == 0).then_some(&**b),
                    Value::Seq(v) => v.get(i),
                    Value::Map(v) => v.get(i / 2).map(|(k, x)| if i % 2 == 0 { k } else { x }),
                    Value::Struct(f) => f.get(i).map(|(_, x)| x),
                    Value::Variant { body, .. } => match body {
                        Body::Unit => None,
                        Body::Newtype(b) => (i == 0).then_some(&**b),
                        Body::Tuple(v) => v.get(i),
                        Body::Struct(f) => f.get(i).map(|(_, x)| x),
                    },
                    _ => None,
                };
                child?.get(rest)
            }
        }
    }

    /// The children's labels (field names where there are some), in order.
    fn labels(&self) -> Vec<String> {
        match self {
            Value::Struct(f) => f.iter().map(|(n, _)| n.to_string()).collect(),
            Value::Variant {
                name,
                body: Body::Struct(f),
                ..
            } => f.iter().map(|(n, _)| format!("{name}.{n}")).collect(),
            Value::Variant { name, body, .. } => {
                let n = match body {
                    Body::Unit => 0,
                    Body::Newtype(_) => 1,
                    Body::Tuple(v) => v.len(),
                    Body::Struct(_) => 0,
                };
                (0..n).map(|i| format!("{name}.{i}")).collect()
            }
            _ => {
                let mut c = self.clone();
                (0..c.children_mut().len()).map(|i| i.to_string()).collect()
            }
        }
    }

    /// Every node below and including this one, as (path, readable name), depth first.
    pub fn paths(&self) -> Vec<(Vec<usize>, String)> {
        let mut out = Vec::new();
        walk(self, &mut Vec::new(), String::new(), &mut out);
        out
    }

    /// The node at `path`.
    pub fn at_mut(&mut self, path: &[usize]) -> &mut Value {
        match path.split_first() {
            None => self,
            Some((&i, rest)) => {
                let mut c = self.children_mut();
                let child: &mut Value = c.swap_remove(i);
                child.at_mut(rest)
            }
        }
    }
}

fn walk(v: &Value, path: &mut Vec<usize>, name: String, out: &mut Vec<(Vec<usize>, String)>) {
    out.push((path.clone(), name.clone()));
    let labels = v.labels();
    let mut copy = v.clone();
    let n = copy.children_mut().len();
    for i in 0..n {
        let child = {
            let mut c = copy.children_mut();
            c.swap_remove(i).clone()
        };
        path.push(i);
        let label = labels.get(i).cloned().unwrap_or_else(|| i.to_string());
        let child_name = if name.is_empty() {
            label
        } else {
            format!("{name}.{label}")
        };
        walk(&child, path, child_name, out);
        path.pop();
    }
}

// ---- serializer: any Serialize into a Value ----------------------------------------------

struct ValueSerializer;

pub struct SeqBuilder(Vec<Value>);
pub struct MapBuilder(Vec<(Value, Value)>, Option<Value>);
pub struct StructBuilder(Vec<(&'static str, Value)>);
pub struct VariantSeq(u32, &'static str, Vec<Value>);
pub struct VariantStruct(u32, &'static str, Vec<(&'static str, Value)>);

impl ser::Serializer for ValueSerializer {
    type Ok = Value;
    type Error = Error;
    type SerializeSeq = SeqBuilder;
    type SerializeTuple = SeqBuilder;
    type SerializeTupleStruct = SeqBuilder;
    type SerializeTupleVariant = VariantSeq;
    type SerializeMap = MapBuilder;
    type SerializeStruct = StructBuilder;
    type SerializeStructVariant = VariantStruct;

    fn serialize_bool(self, v: bool) -> Result<Value, Error> {
        Ok(Value::Bool(v))
    }
    fn serialize_i8(self, v: i8) -> Result<Value, Error> {
        Ok(Value::I64(v.into()))
    }
    fn serialize_i16(self, v: i16) -> Result<Value, Error> {
        Ok(Value::I64(v.into()))
    }
    fn serialize_i32(self, v: i32) -> Result<Value, Error> {
        Ok(Value::I64(v.into()))
    }
    fn serialize_i64(self, v: i64) -> Result<Value, Error> {
        Ok(Value::I64(v))
    }
    fn serialize_i128(self, v: i128) -> Result<Value, Error> {
        Ok(Value::I128(v))
    }
    fn serialize_u8(self, v: u8) -> Result<Value, Error> {
        Ok(Value::U64(v.into()))
    }
    fn serialize_u16(self, v: u16) -> Result<Value, Error> {
        Ok(Value::U64(v.into()))
    }
    fn serialize_u32(self, v: u32) -> Result<Value, Error> {
        Ok(Value::U64(v.into()))
    }
    fn serialize_u64(self, v: u64) -> Result<Value, Error> {
        Ok(Value::U64(v))
    }
    fn serialize_u128(self, v: u128) -> Result<Value, Error> {
        Ok(Value::U128(v))
    }
    fn serialize_f32(self, v: f32) -> Result<Value, Error> {
        Ok(Value::F32(v))
    }
    fn serialize_f64(self, v: f64) -> Result<Value, Error> {
        Ok(Value::F64(v))
    }
    fn serialize_char(self, v: char) -> Result<Value, Error> {
        Ok(Value::Char(v))
    }
    fn serialize_str(self, v: &str) -> Result<Value, Error> {
        Ok(Value::Str(v.to_string()))
    }
    fn serialize_bytes(self, v: &[u8]) -> Result<Value, Error> {
        Ok(Value::Bytes(v.to_vec()))
    }
    fn serialize_none(self) -> Result<Value, Error> {
        Ok(Value::Option(None))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<Value, Error> {
        Ok(Value::Option(Some(Box::new(v.serialize(self)?))))
    }
    fn serialize_unit(self) -> Result<Value, Error> {
        Ok(Value::Unit)
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<Value, Error> {
        Ok(Value::Unit)
    }
    fn serialize_unit_variant(
        self,
        _: &'static str,
        index: u32,
        name: &'static str,
    ) -> Result<Value, Error> {
        Ok(Value::Variant {
            index,
            name,
            body: Body::Unit,
        })
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        v: &T,
    ) -> Result<Value, Error> {
        Ok(Value::Newtype(Box::new(v.serialize(self)?)))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        index: u32,
        name: &'static str,
        v: &T,
    ) -> Result<Value, Error> {
        Ok(Value::Variant {
            index,
            name,
            body: Body::Newtype(Box::new(v.serialize(self)?)),
        })
    }
    fn serialize_seq(self, len: Option<usize>) -> Result<SeqBuilder, Error> {
        Ok(SeqBuilder(Vec::with_capacity(len.unwrap_or(0))))
    }
    fn serialize_tuple(self, len: usize) -> Result<SeqBuilder, Error> {
        Ok(SeqBuilder(Vec::with_capacity(len)))
    }
    fn serialize_tuple_struct(self, _: &'static str, len: usize) -> Result<SeqBuilder, Error> {
        Ok(SeqBuilder(Vec::with_capacity(len)))
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        index: u32,
        name: &'static str,
        _: usize,
    ) -> Result<VariantSeq, Error> {
        Ok(VariantSeq(index, name, Vec::new()))
    }
    fn serialize_map(self, _: Option<usize>) -> Result<MapBuilder, Error> {
        Ok(MapBuilder(Vec::new(), None))
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<StructBuilder, Error> {
        Ok(StructBuilder(Vec::new()))
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        index: u32,
        name: &'static str,
        _: usize,
    ) -> Result<VariantStruct, Error> {
        Ok(VariantStruct(index, name, Vec::new()))
    }
}

impl ser::SerializeSeq for SeqBuilder {
    type Ok = Value;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.0.push(v.serialize(ValueSerializer)?);
        Ok(())
    }
    fn end(self) -> Result<Value, Error> {
        Ok(Value::Seq(self.0))
    }
}

impl ser::SerializeTuple for SeqBuilder {
    type Ok = Value;
    type Error = Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<Value, Error> {
        ser::SerializeSeq::end(self)
    }
}

impl ser::SerializeTupleStruct for SeqBuilder {
    type Ok = Value;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        ser::SerializeSeq::serialize_element(self, v)
    }
    fn end(self) -> Result<Value, Error> {
        ser::SerializeSeq::end(self)
    }
}

impl ser::SerializeTupleVariant for VariantSeq {
    type Ok = Value;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        self.2.push(v.serialize(ValueSerializer)?);
        Ok(())
    }
    fn end(self) -> Result<Value, Error> {
        Ok(Value::Variant {
            index: self.0,
            name: self.1,
            body: Body::Tuple(self.2),
        })
    }
}

impl ser::SerializeMap for MapBuilder {
    type Ok = Value;
    type Error = Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, k: &T) -> Result<(), Error> {
        self.1 = Some(k.serialize(ValueSerializer)?);
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Error> {
        let k = self
            .1
            .take()
            .ok_or_else(|| Error("map value before its key".into()))?;
        self.0.push((k, v.serialize(ValueSerializer)?));
        Ok(())
    }
    fn end(self) -> Result<Value, Error> {
        Ok(Value::Map(self.0))
    }
}

impl ser::SerializeStruct for StructBuilder {
    type Ok = Value;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        self.0.push((key, v.serialize(ValueSerializer)?));
        Ok(())
    }
    fn end(self) -> Result<Value, Error> {
        Ok(Value::Struct(self.0))
    }
}

impl ser::SerializeStructVariant for VariantStruct {
    type Ok = Value;
    type Error = Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        v: &T,
    ) -> Result<(), Error> {
        self.2.push((key, v.serialize(ValueSerializer)?));
        Ok(())
    }
    fn end(self) -> Result<Value, Error> {
        Ok(Value::Variant {
            index: self.0,
            name: self.1,
            body: Body::Struct(self.2),
        })
    }
}

// ---- deserializer: a Value into any Deserialize ------------------------------------------

struct Seq(std::vec::IntoIter<Value>);

impl<'de> de::SeqAccess<'de> for Seq {
    type Error = Error;
    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Error> {
        match self.0.next() {
            Some(v) => seed.deserialize(v).map(Some),
            None => Ok(None),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct Map(std::vec::IntoIter<(Value, Value)>, Option<Value>);

impl<'de> de::MapAccess<'de> for Map {
    type Error = Error;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, Error> {
        match self.0.next() {
            Some((k, v)) => {
                self.1 = Some(v);
                seed.deserialize(k).map(Some)
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, Error> {
        let v = self
            .1
            .take()
            .ok_or_else(|| Error("map value before its key".into()))?;
        seed.deserialize(v)
    }
}

struct Enum(u32, Body);

impl<'de> de::EnumAccess<'de> for Enum {
    type Error = Error;
    type Variant = Body;
    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Body), Error> {
        let de: de::value::U32Deserializer<Error> = self.0.into_deserializer();
        Ok((seed.deserialize(de)?, self.1))
    }
}

impl<'de> de::VariantAccess<'de> for Body {
    type Error = Error;
    fn unit_variant(self) -> Result<(), Error> {
        match self {
            Body::Unit => Ok(()),
            other => Err(Error(format!("unit variant expected, found {other:?}"))),
        }
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, Error> {
        match self {
            Body::Newtype(v) => seed.deserialize(*v),
            other => Err(Error(format!("newtype variant expected, found {other:?}"))),
        }
    }
    fn tuple_variant<V: Visitor<'de>>(self, _: usize, visitor: V) -> Result<V::Value, Error> {
        match self {
            Body::Tuple(v) => visitor.visit_seq(Seq(v.into_iter())),
            other => Err(Error(format!("tuple variant expected, found {other:?}"))),
        }
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self {
            Body::Struct(f) => visitor.visit_seq(Seq(f
                .into_iter()
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .into_iter())),
            other => Err(Error(format!("struct variant expected, found {other:?}"))),
        }
    }
}

fn as_seq(v: Value) -> Result<Vec<Value>, Error> {
    match v {
        Value::Seq(v) => Ok(v),
        Value::Struct(f) => Ok(f.into_iter().map(|(_, v)| v).collect()),
        Value::Unit => Ok(Vec::new()),
        other => Err(Error(format!("sequence expected, found {other:?}"))),
    }
}

impl<'de> de::Deserializer<'de> for Value {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self {
            Value::Bool(b) => visitor.visit_bool(b),
            Value::I64(v) => visitor.visit_i64(v),
            Value::U64(v) => visitor.visit_u64(v),
            Value::I128(v) => visitor.visit_i128(v),
            Value::U128(v) => visitor.visit_u128(v),
            Value::F32(v) => visitor.visit_f32(v),
            Value::F64(v) => visitor.visit_f64(v),
            Value::Char(c) => visitor.visit_char(c),
            Value::Str(s) => visitor.visit_string(s),
            Value::Bytes(b) => visitor.visit_byte_buf(b),
            Value::Unit => visitor.visit_unit(),
            Value::Option(None) => visitor.visit_none(),
            Value::Option(Some(v)) => visitor.visit_some(*v),
            Value::Newtype(v) => visitor.visit_newtype_struct(*v),
            Value::Seq(v) => visitor.visit_seq(Seq(v.into_iter())),
            Value::Map(m) => visitor.visit_map(Map(m.into_iter(), None)),
            Value::Struct(f) => visitor.visit_seq(Seq(f
                .into_iter()
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .into_iter())),
            Value::Variant { index, body, .. } => visitor.visit_enum(Enum(index, body)),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        match self {
            Value::Option(None) => visitor.visit_none(),
            Value::Option(Some(v)) => visitor.visit_some(*v),
            other => Err(Error(format!("option expected, found {other:?}"))),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self {
            Value::Newtype(v) => visitor.visit_newtype_struct(*v),
            other => visitor.visit_newtype_struct(other),
        }
    }

    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, Error> {
        visitor.visit_seq(Seq(as_seq(self)?.into_iter()))
    }

    fn deserialize_tuple<V: Visitor<'de>>(self, _: usize, visitor: V) -> Result<V::Value, Error> {
        self.deserialize_seq(visitor)
    }

    fn deserialize_tuple_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: usize,
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_seq(visitor)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        self.deserialize_seq(visitor)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _: &'static str,
        _: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, Error> {
        match self {
            Value::Variant { index, body, .. } => visitor.visit_enum(Enum(index, body)),
            other => Err(Error(format!("enum expected, found {other:?}"))),
        }
    }

    fn deserialize_unit_struct<V: Visitor<'de>>(
        self,
        _: &'static str,
        visitor: V,
    ) -> Result<V::Value, Error> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit map identifier ignored_any
    }
}
