//! Reaching a kernel's concrete type through its trait object.

use std::any::Any;

/// A value seen as [`Any`], to downcast a task or constraint kernel to its concrete type
/// (and reach its type-specific setters). Implemented for every `'static` type: a kernel
/// writes nothing for it.
pub trait AsAny: Any {
    /// The value as `Any`.
    fn as_any(&self) -> &dyn Any;
    /// The value as mutable `Any`.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any> AsAny for T {
    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
