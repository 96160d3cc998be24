# sources of core/sim
