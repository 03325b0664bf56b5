set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/report/mask_geometry_ant-dir.png"
set title "mask overlap vs task distance, ant-dir"
set xlabel "goal distance"
set ylabel "mean pairwise Jaccard overlap"
set key outside right
set grid
set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05
plot "results/unseen-study/report/mask_geometry_ant-dir.dat" index 0 using 1:2 with lines lw 2 lt 1 title "harmodt-f-s0, near-optimal", "results/unseen-study/report/mask_geometry_ant-dir.dat" index 1 using 1:2 with lines lw 2 lt 2 title "harmodt-f-s1, near-optimal", "results/unseen-study/report/mask_geometry_ant-dir.dat" index 2 using 1:2 with lines lw 2 lt 3 title "harmodt-f-s2, near-optimal"
