set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/paper-tables/report/overlap_harmodt-f-s2_3.png"
set title "mask overlap harmodt-f-s2"
set xtics ("vel-00" 0, "vel-01" 1, "vel-03" 2, "vel-04" 3, "vel-05" 4, "vel-06" 5, "vel-08" 6, "vel-09" 7, "vel-10" 8, "vel-11" 9, "vel-12" 10, "vel-13" 11, "vel-14" 12, "vel-16" 13, "vel-17" 14, "vel-18" 15, "vel-19" 16, "vel-20" 17, "vel-21" 18, "vel-22" 19, "vel-24" 20, "vel-25" 21, "vel-27" 22, "vel-28" 23, "vel-29" 24, "vel-30" 25, "vel-31" 26, "vel-32" 27, "vel-33" 28, "vel-34" 29, "vel-35" 30, "vel-36" 31, "vel-37" 32, "vel-38" 33, "vel-39" 34) rotate by 60 right
set ytics ("vel-00" 0, "vel-01" 1, "vel-03" 2, "vel-04" 3, "vel-05" 4, "vel-06" 5, "vel-08" 6, "vel-09" 7, "vel-10" 8, "vel-11" 9, "vel-12" 10, "vel-13" 11, "vel-14" 12, "vel-16" 13, "vel-17" 14, "vel-18" 15, "vel-19" 16, "vel-20" 17, "vel-21" 18, "vel-22" 19, "vel-24" 20, "vel-25" 21, "vel-27" 22, "vel-28" 23, "vel-29" 24, "vel-30" 25, "vel-31" 26, "vel-32" 27, "vel-33" 28, "vel-34" 29, "vel-35" 30, "vel-36" 31, "vel-37" 32, "vel-38" 33, "vel-39" 34)
set xrange [-0.5:34.5]
set yrange [-0.5:34.5] reverse
set palette rgb 33,13,10
set cblabel "Jaccard overlap"
set view map
plot "results/paper-tables/report/overlap_harmodt-f-s2_3.dat" using 1:2:3 with image notitle
