//! The one way a model stores the coefficients of its right-hand side: a struct of named
//! fields, generic over the number type (`f64` for one trajectory, `F<L>` for L lanes,
//! one column per field), with the lane moves written once by [`lane_coeffs!`].

/// Define a coefficient struct `Name<T = f64>` of named fields, and for `Name<F<L>>`
/// `zeros()`, `set_lane(l, &Name<f64>)` and `lane(l) -> Name<f64>`.
#[macro_export]
macro_rules! lane_coeffs {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* $field:ident),* $(,)? }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name<T = f64> {
            $($(#[$fmeta])* pub $field: T,)*
        }

        impl<const L: usize> $name<$crate::method::simd::F<L>> {
            /// Every lane zero (idle lanes compute harmlessly on them).
            pub fn zeros() -> Self {
                $name { $($field: $crate::method::simd::F([0.0; L]),)* }
            }

            /// Put one trajectory's coefficients into lane `l`.
            #[inline(always)]
            pub fn set_lane(&mut self, l: usize, c: &$name<f64>) {
                $(self.$field.0[l] = c.$field;)*
            }

            /// Lane `l` as scalar coefficients.
            pub fn lane(&self, l: usize) -> $name<f64> {
                $name { $($field: self.$field.0[l],)* }
            }
        }
    };
}
