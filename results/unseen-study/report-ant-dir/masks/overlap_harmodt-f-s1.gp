set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/report-ant-dir/overlap_harmodt-f-s1.png"
set title "mask overlap harmodt-f-s1"
set xtics ("dir-00" 0, "dir-01" 1, "dir-02" 2, "dir-03" 3, "dir-04" 4, "dir-05" 5, "dir-07" 6, "dir-08" 7, "dir-09" 8, "dir-10" 9, "dir-11" 10, "dir-12" 11, "dir-13" 12, "dir-14" 13, "dir-15" 14, "dir-16" 15, "dir-18" 16, "dir-19" 17, "dir-20" 18, "dir-21" 19, "dir-22" 20, "dir-24" 21, "dir-25" 22, "dir-26" 23, "dir-27" 24, "dir-28" 25, "dir-29" 26, "dir-31" 27, "dir-32" 28, "dir-33" 29, "dir-34" 30, "dir-35" 31, "dir-36" 32, "dir-37" 33, "dir-38" 34, "dir-39" 35, "dir-40" 36, "dir-42" 37, "dir-43" 38, "dir-44" 39, "dir-45" 40, "dir-46" 41, "dir-47" 42, "dir-48" 43, "dir-49" 44) rotate by 60 right
set ytics ("dir-00" 0, "dir-01" 1, "dir-02" 2, "dir-03" 3, "dir-04" 4, "dir-05" 5, "dir-07" 6, "dir-08" 7, "dir-09" 8, "dir-10" 9, "dir-11" 10, "dir-12" 11, "dir-13" 12, "dir-14" 13, "dir-15" 14, "dir-16" 15, "dir-18" 16, "dir-19" 17, "dir-20" 18, "dir-21" 19, "dir-22" 20, "dir-24" 21, "dir-25" 22, "dir-26" 23, "dir-27" 24, "dir-28" 25, "dir-29" 26, "dir-31" 27, "dir-32" 28, "dir-33" 29, "dir-34" 30, "dir-35" 31, "dir-36" 32, "dir-37" 33, "dir-38" 34, "dir-39" 35, "dir-40" 36, "dir-42" 37, "dir-43" 38, "dir-44" 39, "dir-45" 40, "dir-46" 41, "dir-47" 42, "dir-48" 43, "dir-49" 44)
set xrange [-0.5:44.5]
set yrange [-0.5:44.5] reverse
set palette rgb 33,13,10
set cblabel "Jaccard overlap"
set view map
plot "results/unseen-study/report-ant-dir/overlap_harmodt-f-s1.dat" using 1:2:3 with image notitle
