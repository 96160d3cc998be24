# sources of core/cloud
