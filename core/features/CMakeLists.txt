# sources of core/features
