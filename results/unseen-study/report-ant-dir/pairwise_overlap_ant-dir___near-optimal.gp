set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/report-ant-dir/pairwise_overlap_ant-dir___near-optimal.png"
set title "mean pairwise Jaccard overlap between tasks, ant-dir / near-optimal"
set xlabel "step"
set ylabel "Jaccard"
set key outside right
set grid
plot "results/unseen-study/report-ant-dir/pairwise_overlap_ant-dir___near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 3 notitle, "results/unseen-study/report-ant-dir/pairwise_overlap_ant-dir___near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 3 title "harmodt-f", "results/unseen-study/report-ant-dir/pairwise_overlap_ant-dir___near-optimal.dat" index 1 using 1:2 with lines lw 2 lt 99 title "two independent random ERK masks (expected)"
