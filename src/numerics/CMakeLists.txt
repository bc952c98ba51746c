# Numerics area: the hand-written routines are header-only
# (include/sabat/numerics/); the build's choice between them and the
# libraries is compiled here once.
target_sources(sabat_numerics PRIVATE switch.cpp)
