# The accuracy contracts of include/sabat/numerics/ (scripts/bench-accuracy.sh
# --numerics runs the same measurements with more samples).
sabat_add_test(test_numerics test_numerics.cpp)
