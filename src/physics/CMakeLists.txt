# Physics area: pure, stateless physics functions.
target_sources(sabat_physics PRIVATE properties.cpp geometry.cpp drag.cpp solar.cpp thermal.cpp)
