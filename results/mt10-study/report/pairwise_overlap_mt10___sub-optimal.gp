set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.png"
set title "mean pairwise Jaccard overlap between tasks, mt10 / sub-optimal"
set xlabel "step"
set ylabel "Jaccard"
set key outside right
set grid
plot "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 4 notitle, "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 0 using 1:2 with lines lw 2 lt 4 title "harmodt-r", "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 1 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 5 notitle, "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 1 using 1:2 with lines lw 2 lt 5 title "harmodt-m", "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 2 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 6 notitle, "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 2 using 1:2 with lines lw 2 lt 6 title "harmodt-f", "results/mt10-study/report/pairwise_overlap_mt10___sub-optimal.dat" index 3 using 1:2 with lines lw 2 lt 99 title "two independent random ERK masks (expected)"
