#include <cstdio>
int main() { std::puts("dstmd: command-line driver under construction"); return 1; }
