# lib/: the optimiser and the control core (C++17 + Eigen inside, C API in lib/include/gaintune/).
# lib/ sees only lib/ (INC_LIB): no link, no plant, no ODE, no LCM.
LIB_SRCS := $(wildcard lib/src/*.cpp)
$(OBJ)/lib/%.o: INC := $(INC_LIB) -Ilib/src

$(LIB_GT): $(LIB_SRCS:%.cpp=$(OBJ)/%.o)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

ALL_TARGETS += $(LIB_GT)

# Benchmarks of the optimiser: the camel regret study and the speed table.
.PHONY: bench-bo
bench-bo: $(BIN)/gaintune
	@mkdir -p $(BUILD)/bench
	$(BIN)/gaintune bench camel --runs 50 --iters 40 --seed 1 --out $(BUILD)/bench/camel.csv
	$(BIN)/gaintune bench speed --regret-seeds 3 --out $(BUILD)/bench/speed.csv
BENCH_TARGETS += bench-bo

# The GP/BO inner loops (Cholesky rows, triangular solves, kernel sums) need -O3's loop
# vectorisation; sanitizer builds keep their own -O1.
ifeq ($(SAN),)
$(OBJ)/lib/src/gp.o $(OBJ)/lib/src/gp_fit.o $(OBJ)/lib/src/bo.o $(OBJ)/lib/src/bo_batch.o $(OBJ)/lib/src/opt.o: CXXFLAGS += -O3
endif
