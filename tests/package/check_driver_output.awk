# Checks the table examples/shear_driver prints (header, then step strain sigma_xy pressure
# coord), run as `shear_driver 256 4000 500` (dt 0.05, rate 1e-3): 8 rows, the steps and
# strains of those arguments, every value finite, pressure > 0, a dense packing's
# coordination, and a positive shear stress once the packing is sheared (strain >= 0.05).
function fail(msg) { print "check_driver_output: " msg " (line " NR ": " $0 ")"; bad = 1; exit 1 }
NR == 1 {
  if ($1 != "step" || $3 != "sigma_xy") fail("unexpected header")
  next
}
{
  if (NF != 5) fail("expected 5 columns")
  for (i = 1; i <= NF; ++i)
    if ($i !~ /^-?[0-9]+(\.[0-9]+)?([eE][-+]?[0-9]+)?$/) fail("not a finite number: " $i)
  rows++
  if ($1 != 500 * rows) fail("step should be " 500 * rows)
  strain = $1 * 0.05 * 1e-3
  if ($2 - strain > 1e-4 || strain - $2 > 1e-4) fail("strain should be " strain)
  if ($4 <= 0) fail("pressure should be positive")
  if ($5 < 3 || $5 > 6) fail("coordination of a dense packing should be in [3, 6]")
  if ($2 >= 0.05 && $3 <= 0) fail("sigma_xy should be positive under shear")
}
END {
  if (bad) exit 1
  if (rows != 8) { print "check_driver_output: " rows " rows, expected 8"; exit 1 }
  print "check_driver_output: " rows " rows, all finite and sensible"
}
