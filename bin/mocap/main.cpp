// SPDX-License-Identifier: MIT
#include <cstdio>
int main() { std::puts("mocap: under construction"); return 0; }
