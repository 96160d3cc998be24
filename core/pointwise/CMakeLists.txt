# sources of core/pointwise
